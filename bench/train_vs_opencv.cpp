// Training time and peak memory: binpick's TrainFromMesh against OpenCV
// contrib's ppf_match_3d::PPF3DDetector::trainModel on the same models.
// Each measurement runs in a forked child, so its peak RSS (ru_maxrss from
// wait4) is that method's alone. Prints a Markdown table.
//
//   bench_train_vs_opencv [--threads N] [--limit-s S] [LM-O models dir]
// Both train at the same relative sampling step (0.04 x diameter); a method
// still running after S seconds (default 60) is reported as "> S".
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/surface_matching.hpp>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "io/mesh_io.hpp"
#include "model/train.hpp"
#include "sim/parts.hpp"

namespace {
using namespace binpick;

struct Measurement {
  double seconds = -1;
  long peak_rss_kb = -1;
};

// Runs `work` (returns seconds) in a child process; returns its time and peak RSS.
// The child is killed after `limit_s` seconds of wall time; seconds is then -1.
template <typename Work>
Measurement InChild(Work&& work, unsigned limit_s) {
  int fds[2];
  if (::pipe(fds) != 0) return {};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::alarm(limit_s);
    const double s = work();
    if (::write(fds[1], &s, sizeof s) != sizeof s) _exit(2);
    _exit(0);
  }
  ::close(fds[1]);
  Measurement m;
  double s = -1;
  if (::read(fds[0], &s, sizeof s) == sizeof s) m.seconds = s;
  ::close(fds[0]);
  int status = 0;
  struct rusage ru {};
  ::wait4(pid, &status, 0, &ru);
  m.peak_rss_kb = ru.ru_maxrss;
  return m;
}

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// OpenCV's input: an N x 6 float matrix of points and unit normals (as its
// sample builds from a PLY with normals).
cv::Mat ToOpenCvCloud(const TriangleMesh& mesh) {
  const std::vector<Vec3f> normals = mesh.HasNormals() ? mesh.normals : ComputeVertexNormals(mesh);
  cv::Mat pc(int(mesh.vertices.size()), 6, CV_32F);
  for (int i = 0; i < pc.rows; ++i) {
    Vec3f n = normals[std::size_t(i)];
    const float len = n.norm();
    n = len > 0 ? Vec3f(n / len) : Vec3f(0, 0, 1);
    float* row = pc.ptr<float>(i);
    for (int k = 0; k < 3; ++k) {
      row[k] = mesh.vertices[std::size_t(i)][k];
      row[3 + k] = n[k];
    }
  }
  return pc;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 0;
  unsigned limit_s = 60;
  std::string lmo_dir;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--limit-s") == 0 && i + 1 < argc) limit_s = unsigned(std::atoi(argv[++i]));
    else lmo_dir = argv[i];
  }
  std::vector<std::pair<std::string, TriangleMesh>> models;
  for (const auto& p : sim::BuiltinParts()) models.emplace_back(p.name, sim::MakeBuiltinPart(p.name));
  if (!lmo_dir.empty() && std::filesystem::is_directory(lmo_dir)) {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(lmo_dir))
      if (e.path().extension() == ".ply") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) models.emplace_back("lmo/" + f.stem().string(), io::ReadPly(f.string()));
  }
  // OpenCV at binpick's relative sampling step (0.04 x diameter), distance step 0.05, 30 angles.
  std::printf("| model | vertices | binpick train s | binpick peak MB | OpenCV trainModel s | OpenCV peak MB | OpenCV / binpick |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const auto& [name, mesh] : models) {
    const Measurement ours = InChild([&] {
      TrainConfig config;
      config.threads = threads;
      const double t0 = Now();
      const PartModel m = TrainFromMesh(mesh, config, name);
      return Now() - t0 + 0.0 * double(m.samples.size());
    }, limit_s);
    auto opencv = [&](double rel_step) {
      return InChild([&] {
        const cv::Mat pc = ToOpenCvCloud(mesh);
        const double t0 = Now();
        cv::ppf_match_3d::PPF3DDetector detector(rel_step, 0.05);
        detector.trainModel(pc);
        return Now() - t0;
      }, limit_s);
    };
    const Measurement cv_same = opencv(0.04);
    auto secs = [&](const Measurement& m) {
      char b[32];
      if (m.seconds < 0) std::snprintf(b, sizeof b, "> %u", limit_s);
      else std::snprintf(b, sizeof b, "%.2f", m.seconds);
      return std::string(b);
    };
    const std::string ratio = cv_same.seconds < 0 ? "> " + std::to_string(int(limit_s / ours.seconds)) + "x"
                                                  : std::to_string(cv_same.seconds / ours.seconds).substr(0, 5) + "x";
    std::printf("| %s | %zu | %s | %.0f | %s | %.0f | %s |\n", name.c_str(), mesh.vertices.size(), secs(ours).c_str(),
                ours.peak_rss_kb / 1024.0, secs(cv_same).c_str(), cv_same.peak_rss_kb / 1024.0, ratio.c_str());
    std::fflush(stdout);
  }
  return 0;
}
