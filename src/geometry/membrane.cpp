// Gauss–Seidel membranes over free points. See membrane.h.
#include <crownlink/core/exceptions.h>
#include <crownlink/core/parallel.h>
#include <crownlink/geometry/membrane.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

namespace crownlink {
namespace {

/// One pass over `slots` (in this order): each moves to the mean of its neighbours as they are at that
/// moment. Returns the largest squared move.
double average_pass(std::span<Vec3> points, const std::vector<int>& slots, std::span<const int> first,
                    std::span<const int> neighbours) {
  double moved2 = 0;
  for (int k : slots) {
    const int b = first[k], e = first[k + 1];
    if (b == e) continue;
    Vec3 avg = Vec3::Zero();
    for (int n = b; n < e; ++n) avg += points[neighbours[n]];
    avg /= static_cast<double>(e - b);
    moved2 = std::max(moved2, (avg - points[k]).squaredNorm());
    points[k] = avg;
  }
  return moved2;
}

/// A group's points for its own thread: x = its free points (local 0..slots), then the fixed points they
/// read (global indices in `fixed`); first/neighbours in local indices.
struct GroupCopy {
  std::vector<Vec3> x;
  std::vector<int> slots, first, neighbours, fixed;
};

void check(std::span<const Vec3> points, int free_count, std::span<const int> first, std::span<const int> neighbours,
           const MembraneOptions& options) {
  const int np = static_cast<int>(points.size());
  if (free_count < 0 || free_count > np)
    throw InputError("average_membrane: " + std::to_string(free_count) + " free points of " + std::to_string(np));
  if (static_cast<int>(first.size()) != free_count + 1 || first.front() != 0 ||
      first.back() != static_cast<int>(neighbours.size()))
    throw InputError("average_membrane: the neighbour ranges must be " + std::to_string(free_count + 1) +
                     " offsets from 0 to " + std::to_string(neighbours.size()));
  for (int k = 0; k < free_count; ++k)
    if (first[k + 1] < first[k])
      throw InputError("average_membrane: the neighbour range of free point " + std::to_string(k) +
                       " ends before it starts");
  for (int w : neighbours)
    if (w < 0 || w >= np)
      throw InputError("average_membrane: neighbour " + std::to_string(w) + " outside the " + std::to_string(np) +
                       " points");
  if (options.max_passes < 0) throw InputError("average_membrane: max_passes must be at least 0");
  if (!(options.settled > 0.0)) throw InputError("average_membrane: settled must be above 0 mm");
  if (options.max_threads < 0) throw InputError("average_membrane: max_threads must be at least 0");
}

}  // namespace

MembraneResult average_membrane(std::span<Vec3> points, int free_count, std::span<const int> first,
                                std::span<const int> neighbours, const MembraneOptions& options) {
  check(points, free_count, first, neighbours, options);
  const int m = free_count;
  auto settled = [&](double moved2) { return std::sqrt(moved2) < options.settled; };  // sqrt is monotone
  const int threads =
      options.max_threads > 0 ? options.max_threads : static_cast<int>(std::thread::hardware_concurrency());
  auto one_loop = [&](const std::vector<int>& slots) {
    MembraneResult result;
    while (result.passes < options.max_passes) {
      ++result.passes;
      if (settled(average_pass(points, slots, first, neighbours))) break;
    }
    return result;
  };
  if (threads < 2 || m < options.min_parallel) {  // one loop whatever the components: skip finding them
    std::vector<int> all(static_cast<size_t>(m));
    std::iota(all.begin(), all.end(), 0);
    return one_loop(all);
  }

  // The components (joined through free neighbours), largest first into the group holding fewer points.
  std::vector<int> component(static_cast<size_t>(m), -1), sizes, stack;
  for (int k0 = 0; k0 < m; ++k0) {
    if (component[k0] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    component[k0] = id;
    stack.assign(1, k0);
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      ++sizes[id];
      for (int n = first[k]; n < first[k + 1]; ++n)
        if (const int w = neighbours[n]; w < m && component[w] < 0) {
          component[w] = id;
          stack.push_back(w);
        }
    }
  }
  std::vector<int> by_size(sizes.size());
  std::iota(by_size.begin(), by_size.end(), 0);
  std::stable_sort(by_size.begin(), by_size.end(), [&](int a, int b) { return sizes[a] > sizes[b]; });
  std::vector<int> group_of(sizes.size());
  int load[2] = {0, 0};
  for (int c : by_size) {
    const int g = load[1] < load[0] ? 1 : 0;
    group_of[c] = g;
    load[g] += sizes[c];
  }
  // Two groups pay for their thread only when both are large (a pass over a thousand points takes a few
  // microseconds; a thread's start, 60).
  const bool two = load[1] > 0 && (options.max_threads >= 2 || std::min(load[0], load[1]) >= m / 4);
  std::vector<int> slots[2];
  for (int k = 0; k < m; ++k) slots[two ? group_of[component[k]] : 0].push_back(k);  // in point order

  if (!two) return one_loop(slots[0]);
  // Each group runs on a compact copy of its own: its free points, then the fixed points they read (which
  // no pass writes). In `points` the groups' free points interleave, so the two threads wrote to the same
  // cache lines and made them bounce between the cores. The same values in the same order: the same sums.
  std::vector<int> local_of(points.size(), -1);
  GroupCopy copy[2];
  for (int g = 0; g < 2; ++g) {
    GroupCopy& c = copy[g];
    const std::vector<int>& own = slots[g];
    for (size_t i = 0; i < own.size(); ++i) {
      local_of[static_cast<size_t>(own[i])] = static_cast<int>(i);
      c.x.push_back(points[static_cast<size_t>(own[i])]);
    }
    c.first.push_back(0);
    for (const int k : own) {
      for (int n = first[k]; n < first[k + 1]; ++n) {
        const int w = neighbours[n];
        int& l = local_of[static_cast<size_t>(w)];
        if (l < 0) {  // a fixed point (a free neighbour is in this group: numbered above)
          assert(w >= m);
          l = static_cast<int>(c.x.size());
          c.x.push_back(points[static_cast<size_t>(w)]);
          c.fixed.push_back(w);
        }
        c.neighbours.push_back(l);
      }
      c.first.push_back(static_cast<int>(c.neighbours.size()));
    }
    c.slots.resize(own.size());
    std::iota(c.slots.begin(), c.slots.end(), 0);
    for (const int k : own) local_of[static_cast<size_t>(k)] = -1;
    for (const int w : c.fixed) local_of[static_cast<size_t>(w)] = -1;
  }
  MembraneResult result;
  result.groups = 2;
  int done[2] = {0, 0};         // passes each group ran
  double last[2] = {0.0, 0.0};  // the largest squared move of its last pass
  auto run_to = [&](int g, int passes, bool until_settled) {
    GroupCopy& c = copy[g];
    while (done[g] < passes) {
      last[g] = average_pass(c.x, c.slots, c.first, c.neighbours);
      ++done[g];
      if (until_settled && settled(last[g])) return;
    }
  };
  auto write_back = [&] {
    for (int g = 0; g < 2; ++g)
      for (size_t i = 0; i < slots[g].size(); ++i) points[static_cast<size_t>(slots[g][i])] = copy[g].x[i];
  };
  parallel_for(
      2, [&](int g) { run_to(g, options.max_passes, true); }, 1);
  // The one loop ends at the first pass where every group is settled: not before the later group's first.
  for (int target = std::max(done[0], done[1]);; ++target) {
    if (done[0] < target || done[1] < target)
      parallel_for(
          2, [&](int g) { run_to(g, target, false); }, 1);
    if (target >= options.max_passes || (settled(last[0]) && settled(last[1]))) {
      result.passes = target;
      write_back();
      return result;
    }
  }
}

}  // namespace crownlink
