// Report: blocks collected in memory, written as index.html + report.md + PNGs.
// Only Write, InspectReportDir and CheckReportDir touch the file system.
#include "eval/report.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/image_io.hpp"

namespace binpick::eval {
namespace {

namespace fs = std::filesystem;

// index.html carries this line; InspectReportDir looks for it.
constexpr const char* kGeneratorMeta = "<meta name=\"generator\" content=\"binpick report\">";

constexpr const char* kStyle =
    "body{font-family:-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;"
    "padding:0 1em;color:#222;line-height:1.45}"
    "table{border-collapse:collapse;margin:1em 0;font-size:0.92em}"
    "th,td{border:1px solid #ccc;padding:0.3em 0.6em}"
    "th{background:#f2f2f2}"
    "td:not(:first-child){text-align:right;font-variant-numeric:tabular-nums}"
    "tbody tr:nth-child(even){background:#fafafa}"
    "figure{margin:1.2em 0}"
    "figure img{max-width:100%;height:auto;border:1px solid #ddd}"
    "figcaption{font-size:0.9em;color:#555;margin-top:0.3em}";

bool ValidFigureName(const std::string& name) {
  if (name.size() < 5 || name.size() > 200 || name.compare(name.size() - 4, 4, ".png") != 0) return false;
  const unsigned char first = static_cast<unsigned char>(name[0]);
  if (!std::isalnum(first)) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    const unsigned char u = static_cast<unsigned char>(c);
    return std::isalnum(u) || c == '.' || c == '_' || c == '-';
  });
}

bool IsReportFileName(const std::string& name) {
  if (name == "index.html" || name == "report.md") return true;
  if (name.find(".tmp-") != std::string::npos) return true;  // left by an interrupted atomic write
  return ValidFigureName(name);
}

std::string ReadPrefix(const fs::path& path, std::size_t n) {
  std::ifstream f(path, std::ios::binary);
  std::string s(n, '\0');
  f.read(s.data(), std::streamsize(n));
  s.resize(std::size_t(std::max<std::streamsize>(0, f.gcount())));
  return s;
}

std::string MarkdownCell(const std::string& text) {
  std::string s = EscapeMarkdown(text);
  return s.empty() ? " " : s;
}

}  // namespace

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string EscapeMarkdown(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '\\': case '`': case '*': case '_': case '[': case ']': case '<': case '>': case '#': case '|':
        out += '\\';
        out += c;
        break;
      case '\n': case '\r': out += ' '; break;
      default: out += c;
    }
  }
  return out;
}

Report::Report(std::string title) : title_(std::move(title)) {}

void Report::Heading(const std::string& text, int level) {
  Block b;
  b.kind = Block::Kind::kHeading;
  b.level = std::clamp(level, 1, 6);
  b.text = text;
  blocks_.push_back(std::move(b));
}

void Report::Paragraph(const std::string& text) {
  Block b;
  b.kind = Block::Kind::kParagraph;
  b.text = text;
  blocks_.push_back(std::move(b));
}

void Report::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  Block b;
  b.kind = Block::Kind::kTable;
  b.header = header;
  b.rows = rows;
  // Rows shorter than the header get empty cells; a longer row is the caller's mistake.
  for (std::size_t r = 0; r < b.rows.size(); ++r) {
    if (b.rows[r].size() > header.size())
      throw InputError("report table", "row " + std::to_string(r + 1) + " has " + std::to_string(b.rows[r].size()) +
                                           " cells but the header has " + std::to_string(header.size()));
    b.rows[r].resize(header.size());
  }
  blocks_.push_back(std::move(b));
}

void Report::Figure(const std::string& file_name, const RgbImage& image, const std::string& caption) {
  Block b;
  b.kind = Block::Kind::kFigure;
  b.file_name = file_name;
  b.image = image;
  b.text = caption;
  blocks_.push_back(std::move(b));
}

void Report::Plot(const std::string& file_name, const PlotSpec& spec, const std::string& caption) {
  Figure(file_name, RenderPlot(spec), caption);
}

std::string Report::Html() const {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n" << kGeneratorMeta << "\n<title>"
    << EscapeHtml(title_) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n<h1>" << EscapeHtml(title_)
    << "</h1>\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::Kind::kHeading:
        h << "<h" << b.level << ">" << EscapeHtml(b.text) << "</h" << b.level << ">\n";
        break;
      case Block::Kind::kParagraph: h << "<p>" << EscapeHtml(b.text) << "</p>\n"; break;
      case Block::Kind::kTable:
        h << "<table>\n<thead><tr>";
        for (const std::string& c : b.header) h << "<th>" << EscapeHtml(c) << "</th>";
        h << "</tr></thead>\n<tbody>\n";
        for (const auto& row : b.rows) {
          h << "<tr>";
          for (const std::string& c : row) h << "<td>" << EscapeHtml(c) << "</td>";
          h << "</tr>\n";
        }
        h << "</tbody>\n</table>\n";
        break;
      case Block::Kind::kFigure:
        h << "<figure><img src=\"" << EscapeHtml(b.file_name) << "\" alt=\"" << EscapeHtml(b.text) << "\" width=\""
          << b.image.width << "\" height=\"" << b.image.height << "\"><figcaption>" << EscapeHtml(b.text)
          << "</figcaption></figure>\n";
        break;
    }
  }
  h << "</body>\n</html>\n";
  return h.str();
}

std::string Report::Markdown() const {
  std::ostringstream m;
  m << "# " << EscapeMarkdown(title_) << "\n";
  for (const Block& b : blocks_) {
    m << "\n";
    switch (b.kind) {
      case Block::Kind::kHeading: m << std::string(std::size_t(b.level), '#') << " " << EscapeMarkdown(b.text) << "\n"; break;
      case Block::Kind::kParagraph: m << EscapeMarkdown(b.text) << "\n"; break;
      case Block::Kind::kTable: {
        if (b.header.empty()) break;
        m << "|";
        for (const std::string& c : b.header) m << " " << MarkdownCell(c) << " |";
        m << "\n|";
        for (std::size_t i = 0; i < b.header.size(); ++i) m << (i == 0 ? " --- |" : " ---: |");
        m << "\n";
        for (const auto& row : b.rows) {
          m << "|";
          for (const std::string& c : row) m << " " << MarkdownCell(c) << " |";
          m << "\n";
        }
        break;
      }
      case Block::Kind::kFigure:
        m << "![" << EscapeMarkdown(b.text) << "](" << b.file_name << ")\n\n*" << EscapeMarkdown(b.text) << "*\n";
        break;
    }
  }
  return m.str();
}

void Report::Write(const std::string& dir) const {
  // Everything is checked before the first byte is written.
  std::set<std::string> names;
  for (const Block& b : blocks_) {
    if (b.kind != Block::Kind::kFigure) continue;
    const std::string where = (fs::path(dir) / b.file_name).string();
    if (!ValidFigureName(b.file_name))
      throw InputError(where, "is not a valid figure name: use a plain file name of letters, digits, '.', '_' or '-' "
                              "ending in .png, without folders");
    if (!names.insert(b.file_name).second) throw InputError(where, "is used by two figures of the report");
    if (b.image.width <= 0 || b.image.height <= 0 ||
        b.image.data.size() != std::size_t(b.image.width) * std::size_t(b.image.height) * 3)
      throw InputError(where, "figure image is empty or its size does not match its pixels");
  }
  const ReportDirState state = InspectReportDir(dir);
  CheckReportDir(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir, "cannot create the report folder: " + ec.message());

  for (const Block& b : blocks_)
    if (b.kind == Block::Kind::kFigure) io::WriteRgbPng((fs::path(dir) / b.file_name).string(), b.image);
  io::WriteFileAtomic((fs::path(dir) / "report.md").string(), Markdown());
  io::WriteFileAtomic((fs::path(dir) / "index.html").string(), Html());

  if (state == ReportDirState::kPreviousReport) {
    // The folder was checked to hold only report files: drop the figures of the old report.
    std::vector<fs::path> stale;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && ValidFigureName(name) && !names.count(name)) stale.push_back(entry.path());
    }
    for (const fs::path& p : stale) fs::remove(p, ec);
  }
}

ReportDirState InspectReportDir(const std::string& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (ec || st.type() == fs::file_type::not_found) return ReportDirState::kAbsent;
  if (!fs::is_directory(dir, ec)) return ReportDirState::kForeign;
  bool empty = true, has_index = false;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    empty = false;
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || entry.is_symlink() || !IsReportFileName(name)) return ReportDirState::kForeign;
    if (name == "index.html") has_index = true;
  }
  if (ec) return ReportDirState::kForeign;
  if (empty) return ReportDirState::kEmpty;
  if (!has_index) return ReportDirState::kForeign;
  const std::string head = ReadPrefix(fs::path(dir) / "index.html", 4096);
  return head.find(kGeneratorMeta) != std::string::npos ? ReportDirState::kPreviousReport : ReportDirState::kForeign;
}

void CheckReportDir(const std::string& dir) {
  switch (InspectReportDir(dir)) {
    case ReportDirState::kAbsent:
    case ReportDirState::kEmpty:
    case ReportDirState::kPreviousReport: return;
    case ReportDirState::kForeign: break;
  }
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(dir, "exists and is not a folder; give a new or empty folder for the report");
  throw InputError(dir, "is a folder that holds files other than a previous binpick report; the report would "
                        "overwrite them, so choose a new or empty folder (or delete its contents yourself)");
}

}  // namespace binpick::eval
