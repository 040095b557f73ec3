#pragma once
// States stored as rows of a flat array (the training pairs' and datasets' layout), and the
// pairs' one convention: a quaternion (S::kQuatOffset) with qw ≥ 0.
#include <cstddef>
#include <vector>

#include "mpcmpnet/systems/system.hpp"

namespace mpcmpnet {

template <System S>
void canonicalize(typename S::State& x) {
  if constexpr (requires { S::kQuatOffset; }) {
    if (x[S::kQuatOffset + 3] < 0)
      for (int i = 0; i < 4; ++i) x[S::kQuatOffset + i] = -x[S::kQuatOffset + i];
  }
}

// Row i of v (state_dim values per row).
template <System S>
typename S::State state_row(const std::vector<double>& v, std::size_t i) {
  typename S::State x;
  for (int k = 0; k < S::kStateDim; ++k) x[k] = v[i * S::kStateDim + k];
  return x;
}

// Appends x, canonicalised, as a row.
template <System S>
void push_canonical(std::vector<double>& v, typename S::State x) {
  canonicalize<S>(x);
  v.insert(v.end(), x.begin(), x.end());
}

}  // namespace mpcmpnet
