// LEMON 1.3 (Debian 12) keeps node and arc maps of class types in its
// ArrayMap, which calls std::allocator::construct and destroy: both are gone
// in C++20.  Its own extension point, DefaultMapSelector, lets a value type
// use VectorMap (a std::vector) instead, as LEMON already does for numbers and
// pointers.  Every class type we keep in a map, and the Node and Arc types
// LEMON's own algorithms keep in theirs, is listed here.  Include this before
// any map of these types is used (view_graph.h does).
#pragma once

#include <lemon/bits/default_map.h>
#include <lemon/bits/vector_map.h>
#include <lemon/list_graph.h>

#include <array>
#include <opencv2/core/matx.hpp>

#include "features/camera_model.h"
#include "graph/rotation.h"

#define MICROSNAP_LEMON_VECTOR_MAP(...)          \
  template <typename G, typename I>              \
  struct DefaultMapSelector<G, I, __VA_ARGS__> { \
    typedef VectorMap<G, I, __VA_ARGS__> Map;    \
  }

namespace lemon {
MICROSNAP_LEMON_VECTOR_MAP(std::array<float, 64>);
MICROSNAP_LEMON_VECTOR_MAP(cv::Vec3d);
MICROSNAP_LEMON_VECTOR_MAP(microsnap::features::Bearing);
MICROSNAP_LEMON_VECTOR_MAP(microsnap::graph::Rotation2);
MICROSNAP_LEMON_VECTOR_MAP(microsnap::graph::BearingDeg);
MICROSNAP_LEMON_VECTOR_MAP(ListDigraphBase::Node);
MICROSNAP_LEMON_VECTOR_MAP(ListDigraphBase::Arc);
}  // namespace lemon

#undef MICROSNAP_LEMON_VECTOR_MAP
