#pragma once
/// @file membrane.h
/// A membrane over free points held by fixed ones: Gauss–Seidel 1-ring averaging, pass after pass in the
/// points' order, until it settles. The thickness solve (design/thickness_solve.h) spans one over the
/// abutment vertices no ray placed and over the patches it repairs, then sends them down to ∂E.
#include <crownlink/mesh/tri_mesh.h>

#include <span>

namespace crownlink {

/// Settings of average_membrane().
struct MembraneOptions {
  int max_passes = 500;   ///< at most this many passes; >= 0
  double settled = 1e-4;  ///< mm: the first pass that moves no free point this far or farther is the last; > 0
  /// 0 = two threads when the hardware has them and the free points make two groups worth it (below);
  /// 1 = the calling thread only; 2 or more = two groups whenever there are. The result does not depend on it.
  int max_threads = 0;
  int min_parallel = 1024;  ///< fewer free points than this: one group
};

/// What average_membrane() did.
struct MembraneResult {
  int passes = 0;  ///< passes run (each over every free point)
  int groups = 1;  ///< 2 when the components ran as two groups
};

/// Averages the free points [0, free_count) of `points` (#P, mm; the others are fixed): in each pass
/// free point k, in increasing k, moves to the mean of neighbours[first[k], first[k + 1]) (indices into
/// `points`) as they are at that moment; a point without neighbours stays. Passes run until one moves no
/// free point options.settled or farther, or options.max_passes ran.
///
/// Free points joined only through fixed ones do not see each other, and the result depends on the order
/// only within such a component. So the components may run as two groups on two threads, each pass for
/// pass as the one loop runs it, each on a compact copy of its points (its writes and the other's never share a
/// cache line), stopping where it stops (not before the pass where the later group first
/// settles, then at the first pass where both are settled): the same values, bit for bit.
/// @throws InputError when first does not have free_count + 1 entries rising from 0 to neighbours.size(),
///   a neighbour index is outside `points`, free_count is outside [0, #P], or an option is out of range.
MembraneResult average_membrane(std::span<Vec3> points, int free_count, std::span<const int> first,
                                std::span<const int> neighbours, const MembraneOptions& options = {});

}  // namespace crownlink
