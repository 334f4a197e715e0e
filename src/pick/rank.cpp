// Ranking strategies: highest first (001 §4.1), occlusion-free first
// (003 / 004), detection score, closest to the bin centre. Each term is
// normalised to [0, 1] over the candidates (1 = best), so weights combine them.
#include <algorithm>
#include <map>
#include <cstdio>
#include <limits>

#include "core/error.hpp"
#include "pick/pick.hpp"

namespace binpick {

std::string ToString(RankStrategy s) {
  switch (s) {
    case RankStrategy::kHighest: return "highest";
    case RankStrategy::kOcclusionFree: return "occlusion_free";
    case RankStrategy::kScore: return "score";
    case RankStrategy::kCentre: return "centre";
  }
  return "?";
}

RankStrategy ParseRankStrategy(const std::string& name) {
  if (name == "highest") return RankStrategy::kHighest;
  if (name == "occlusion_free" || name == "occlusion-free") return RankStrategy::kOcclusionFree;
  if (name == "score") return RankStrategy::kScore;
  if (name == "centre" || name == "center") return RankStrategy::kCentre;
  throw UsageError("unknown ranking strategy \"" + name + "\"; known: highest, occlusion-free, score, centre");
}

std::string DescribeStrategy(const std::vector<RankTerm>& terms) {
  std::string s;
  for (const RankTerm& t : terms) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "*%g", t.weight);
    if (!s.empty()) s += "+";
    s += ToString(t.strategy) + buf;
  }
  return s.empty() ? "none" : s;
}

namespace {
double Key(const Pick& p, RankStrategy s) {
  switch (s) {
    case RankStrategy::kHighest: return p.height_mm;
    case RankStrategy::kOcclusionFree: return -p.occluded_fraction;
    case RankStrategy::kScore: return p.score;
    case RankStrategy::kCentre: return -p.centre_distance_mm;
  }
  return 0;
}
}  // namespace

void RankPicks(std::vector<Pick>& picks, const std::vector<RankTerm>& terms) {
  for (Pick& p : picks) p.rank_value = 0;
  for (const RankTerm& t : terms) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Pick& p : picks) lo = std::min(lo, Key(p, t.strategy)), hi = std::max(hi, Key(p, t.strategy));
    const double range = hi - lo;
    for (Pick& p : picks) p.rank_value += t.weight * (range > 1e-12 ? (Key(p, t.strategy) - lo) / range : 1.0);
  }
  std::stable_sort(picks.begin(), picks.end(), [](const Pick& a, const Pick& b) {
    const bool ca = a.conflicting_instance >= 0, cb = b.conflicting_instance >= 0;
    if (ca != cb) return cb;
    if (a.tight_clearance != b.tight_clearance) return b.tight_clearance;
    if (a.rank_value != b.rank_value) return a.rank_value > b.rank_value;
    return a.instance < b.instance;
  });
}

std::string ToString(CellAction a) {
  switch (a) {
    case CellAction::kPick: return "pick";
    case CellAction::kEmpty: return "empty";
    case CellAction::kRescan: return "rescan";
    case CellAction::kStir: return "stir";
  }
  return "?";
}

CellAdvice AdviseCell(const PickResult& r) {
  CellAdvice a;
  const bool clear = std::any_of(r.picks.begin(), r.picks.end(),
                                 [](const Pick& p) { return !p.tight_clearance && p.conflicting_instance < 0; });
  if (clear) {
    a.action = CellAction::kPick;
    a.reason = std::to_string(r.picks.size()) + " feasible pick(s)";
    return a;
  }
  if (r.rejected.empty() && r.picks.empty()) {
    a.action = CellAction::kEmpty;
    a.reason = "nothing detected";
    return a;
  }
  std::map<std::string, int> counts;
  int seen_badly = 0;
  for (const Rejection& x : r.rejected) {
    ++counts[ToString(x.code)];
    seen_badly += x.code == RejectCode::kLowScore || x.code == RejectCode::kOutsideImage;
  }
  std::string words;
  for (const auto& [code, n] : counts) words += (words.empty() ? "" : ", ") + std::to_string(n) + " " + code;
  if (!r.picks.empty()) {
    a.action = CellAction::kRescan;
    a.reason = std::to_string(r.picks.size()) + " pick(s), all tight or in a pose conflict" + (words.empty() ? "" : "; rejected: " + words);
  } else if (2 * seen_badly > int(r.rejected.size())) {
    a.action = CellAction::kRescan;
    a.reason = "parts seen too poorly to pick: " + words;
  } else {
    a.action = CellAction::kStir;
    a.reason = "no part can be taken where it lies: " + words;
  }
  return a;
}

}  // namespace binpick
