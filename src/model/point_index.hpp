#pragma once
// Nearest-neighbour and radius queries over a borrowed set of 3D points
// (nanoflann kd-tree). Internal to the model component.
//
// Ownership: the index borrows `points`; the vector must outlive the index and
// must not change while it exists. Thread-safety: after construction all
// queries are const and may run concurrently.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <nanoflann.hpp>

#include "core/types.hpp"

namespace binpick::model_detail {

class PointIndex {
 public:
  explicit PointIndex(const std::vector<Vec3f>& points)
      : adaptor_{&points}, tree_(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree_.buildIndex();
  }
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  std::size_t size() const { return adaptor_.points->size(); }

  // Index of the nearest point and its squared distance; returns false for an empty set.
  bool Nearest(const Vec3f& q, std::uint32_t& index, float& squared_distance) const {
    if (size() == 0) return false;
    std::size_t idx = 0;
    float d2 = 0;
    nanoflann::KNNResultSet<float, std::size_t> result(1);
    result.init(&idx, &d2);
    tree_.findNeighbors(result, q.data(), nanoflann::SearchParams());
    index = std::uint32_t(idx);
    squared_distance = d2;
    return true;
  }

  // Up to k nearest points, nearest first; returns how many were found.
  std::size_t Knn(const Vec3f& q, std::size_t k, std::size_t* indices, float* squared_distances) const {
    if (size() == 0 || k == 0) return 0;
    nanoflann::KNNResultSet<float, std::size_t> result(k);
    result.init(indices, squared_distances);
    tree_.findNeighbors(result, q.data(), nanoflann::SearchParams());
    return result.size();
  }

  // Indices of all points within `radius` of q (inclusive), in increasing index order.
  void Radius(const Vec3f& q, float radius, std::vector<std::uint32_t>& out) const {
    out.clear();
    if (size() == 0) return;
    std::vector<std::pair<std::size_t, float>> hits;
    nanoflann::RadiusResultSet<float, std::size_t> result(radius * radius, hits);
    tree_.findNeighbors(result, q.data(), nanoflann::SearchParams(32, 0.0f, false));
    out.reserve(hits.size());
    for (const auto& h : hits) out.push_back(std::uint32_t(h.first));
    std::sort(out.begin(), out.end());
  }

 private:
  struct Adaptor {
    const std::vector<Vec3f>* points;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    float kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][int(dim)]; }
    template <class Bbox>
    bool kdtree_get_bbox(Bbox&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3,
                                                   std::size_t>;
  Adaptor adaptor_;
  Tree tree_;
};

}  // namespace binpick::model_detail
