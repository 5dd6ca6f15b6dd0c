// The analysis' order (reverse Cuthill-McKee on the core, leaf chains interleaved) and the symbolic
// estimate of the frontal factorisation.
#include <algorithm>
#include <chrono>
#include <limits>

#include "armplan/kkt/ldl.hpp"

namespace armplan::kkt {
namespace {

// The analysis' clock: read at the start and after every kWorkPerReading vertices and entries
// visited (a few milliseconds of work), throwing AnalysisDeadlinePassed once the deadline is past.
// An analysis of a few hundred thousand rows takes hundreds of milliseconds in one call, where
// Ipopt's callbacks cannot stop it.
class Watch {
 public:
  explicit Watch(std::int64_t deadline_ns)
      : deadline_ns_(deadline_ns), next_(deadline_ns != 0 ? 0 : std::numeric_limits<std::int64_t>::max()) {
    count(0);
  }
  void count(std::int64_t work) {
    done_ += work;
    if (__builtin_expect(done_ >= next_, 0)) read();
  }

 private:
  static constexpr std::int64_t kWorkPerReading = 1 << 16;
  __attribute__((noinline, cold)) void read() {
    next_ = done_ + kWorkPerReading;
    const auto now = std::chrono::steady_clock::now().time_since_epoch();
    if (std::chrono::duration_cast<std::chrono::nanoseconds>(now).count() > deadline_ns_) throw AnalysisDeadlinePassed{};
  }
  std::int64_t deadline_ns_ = 0;
  std::int64_t next_ = 0;
  std::int64_t done_ = 0;
};

struct Graph {
  std::vector<int> start;  // n + 1
  std::vector<int> adj;
  int degree(int v) const { return start[v + 1] - start[v]; }
};

Graph build_graph(const Coordinates& p, Watch& watch) {
  const int n = p.n;
  Graph g;
  g.start.assign(static_cast<size_t>(n) + 1, 0);
  auto valid = [&](int e, int& i, int& j) {
    i = p.row[e] - p.base;
    j = p.col[e] - p.base;
    return i >= 0 && i < n && j >= 0 && j < n && i != j;
  };
  int i = 0, j = 0;
  for (int e = 0; e < p.nz; ++e)
    if (valid(e, i, j)) ++g.start[i + 1], ++g.start[j + 1];
  watch.count(p.nz);
  for (int v = 0; v < n; ++v) g.start[v + 1] += g.start[v];
  g.adj.resize(static_cast<size_t>(g.start[n]));
  std::vector<int> fill(g.start.begin(), g.start.end() - 1);
  for (int e = 0; e < p.nz; ++e)
    if (valid(e, i, j)) g.adj[fill[i]++] = j, g.adj[fill[j]++] = i;
  watch.count(p.nz);
  // Sort and deduplicate each list, compacting in place.
  int out = 0;
  for (int v = 0; v < n; ++v) {
    auto b = g.adj.begin() + g.start[v], en = g.adj.begin() + g.start[v + 1];
    std::sort(b, en);
    const auto last = std::unique(b, en);
    const int begin_out = out;
    for (auto it = b; it != last; ++it) g.adj[out++] = *it;
    g.start[v] = begin_out;
    watch.count(1 + (en - b));
  }
  g.start[n] = out;
  g.adj.resize(static_cast<size_t>(out));
  return g;
}

// Breadth-first level structure from `root`; returns the vertices in BFS order with neighbours
// taken by increasing degree (Cuthill-McKee), and the depth of the last level.
int bfs(const Graph& g, int root, std::vector<int>& mark, int stamp, std::vector<int>& visit,
        std::vector<int>& level_of, std::vector<int>& scratch, Watch& watch) {
  visit.clear();
  visit.push_back(root);
  mark[root] = stamp;
  level_of[root] = 0;
  int depth = 0;
  for (size_t head = 0; head < visit.size(); ++head) {
    const int v = visit[head];
    scratch.clear();
    for (int k = g.start[v]; k < g.start[v + 1]; ++k) {
      const int w = g.adj[k];
      if (mark[w] != stamp) {
        mark[w] = stamp;
        level_of[w] = level_of[v] + 1;
        scratch.push_back(w);
      }
    }
    std::sort(scratch.begin(), scratch.end(), [&](int a, int b) {
      return g.degree(a) != g.degree(b) ? g.degree(a) < g.degree(b) : a < b;
    });
    for (int w : scratch) visit.push_back(w);
    if (!scratch.empty()) depth = std::max(depth, level_of[v] + 1);
    watch.count(1 + g.degree(v));
  }
  return depth;
}

// Reverse Cuthill-McKee on g: order[p] is the vertex (of g) assembled p-th.
std::vector<int> rcm(const Graph& g, Watch& watch) {
  const int n = static_cast<int>(g.start.size()) - 1;
  std::vector<int> order;
  if (n <= 0) return order;
  order.reserve(static_cast<size_t>(n));
  std::vector<int> mark(static_cast<size_t>(n), 0), level_of(static_cast<size_t>(n), 0);
  std::vector<char> done(static_cast<size_t>(n), 0);
  std::vector<int> visit, scratch;
  int stamp = 0;
  // Components in order of their smallest-degree vertex (ties: lowest index).
  std::vector<int> by_degree(static_cast<size_t>(n));
  for (int v = 0; v < n; ++v) by_degree[v] = v;
  std::stable_sort(by_degree.begin(), by_degree.end(), [&](int a, int b) { return g.degree(a) < g.degree(b); });
  watch.count(n);
  for (int seed : by_degree) {
    if (done[seed]) continue;
    // Pseudo-peripheral root (George-Liu): restart from a minimum-degree vertex of the last level
    // while the eccentricity grows.
    int root = seed;
    int depth = bfs(g, root, mark, ++stamp, visit, level_of, scratch, watch);
    for (int round = 0; round < 8; ++round) {
      int candidate = -1;
      for (int v : visit)
        if (level_of[v] == depth && (candidate < 0 || g.degree(v) < g.degree(candidate))) candidate = v;
      if (candidate < 0 || candidate == root) break;
      const int d = bfs(g, candidate, mark, ++stamp, visit, level_of, scratch, watch);
      if (d <= depth) {
        bfs(g, root, mark, ++stamp, visit, level_of, scratch, watch);  // keep the better root's ordering
        break;
      }
      root = candidate;
      depth = d;
    }
    for (int v : visit) done[v] = 1;
    // Reverse within the component.
    order.insert(order.end(), visit.rbegin(), visit.rend());
  }
  return order;
}

enum Role : char { kCore, kLeaf, kHead };

// Leaves and heads (see elimination_order). A leaf has degree 1 and a neighbour of higher degree
// (an isolated pair stays in the core). A head has a leaf and at least one other neighbour, and is
// stripped unless one of those is stripped already: stripped heads form an independent set, so
// every neighbour of a head that is not its leaf stays in the core. Heads are taken by increasing
// degree: a row's multiplier (a few entries) before a variable it touches (many), which then stays
// in the core.
std::vector<char> classify(const Graph& g) {
  const int n = static_cast<int>(g.start.size()) - 1;
  std::vector<char> role(static_cast<size_t>(n), kCore);
  for (int v = 0; v < n; ++v)
    if (g.degree(v) == 1 && g.degree(g.adj[g.start[v]]) > 1) role[v] = kLeaf;
  std::vector<int> heads;
  for (int v = 0; v < n; ++v) {
    if (role[v] != kCore) continue;
    int leaves = 0;
    for (int k = g.start[v]; k < g.start[v + 1]; ++k) leaves += role[g.adj[k]] == kLeaf;
    if (leaves > 0 && leaves < g.degree(v)) heads.push_back(v);
  }
  std::stable_sort(heads.begin(), heads.end(), [&](int a, int b) { return g.degree(a) < g.degree(b); });
  for (int h : heads) {
    bool independent = true;
    for (int k = g.start[h]; k < g.start[h + 1] && independent; ++k) independent = role[g.adj[k]] != kHead;
    if (independent) role[h] = kHead;
  }
  return role;
}

}  // namespace

std::vector<int> rcm_order(const Coordinates& pattern) {
  if (pattern.n <= 0) return {};
  Watch no_deadline(0);
  return rcm(build_graph(pattern, no_deadline), no_deadline);
}

std::vector<int> elimination_order(const Coordinates& pattern, std::int64_t deadline_ns) {
  const int n = pattern.n;
  if (n <= 0) return {};
  Watch watch(deadline_ns);
  const Graph g = build_graph(pattern, watch);
  const std::vector<char> role = classify(g);
  std::vector<int> plain = rcm(g, watch);
  if (std::all_of(role.begin(), role.end(), [](char r) { return r == kCore; })) return plain;

  // The core keeps its place in RCM's order of the whole graph. Not RCM of the core alone: heads
  // are what connects the core across stages (the dynamics rows' multipliers are heads when the
  // controls are leaves), and without them the core falls apart into components ordered by index.
  std::vector<int> core_order, core_pos(static_cast<size_t>(n), -1);
  for (int v : plain)
    if (role[v] == kCore) core_pos[v] = static_cast<int>(core_order.size()), core_order.push_back(v);
  // Every stripped vertex is assembled just before a core vertex. A head goes just before the
  // first of its core neighbours: the latest point at which none of them has been assembled.
  // Earlier, more of them would enter the front before their time; later, the head would sit in
  // the front, unassembled, from that neighbour's assembly on (and with it every head of the
  // stage: the width RCM had). Its leaves go just before it, so the chain is eliminated at once.
  // Buckets by core position p: slot 2p holds the heads (with their chains), slot 2p + 1 the
  // leaves of the core vertex itself, which pivot with it when their own pivot fails and so should
  // wait for it the shortest time. Stable in the vertex index.
  const int cores = static_cast<int>(core_order.size());
  std::vector<int> slot(static_cast<size_t>(n), -1);
  for (int v = 0; v < n; ++v) {
    if (role[v] == kHead) {
      int first = cores;
      for (int k = g.start[v]; k < g.start[v + 1]; ++k)
        if (role[g.adj[k]] == kCore) first = std::min(first, core_pos[g.adj[k]]);
      slot[v] = 2 * first;
    } else if (role[v] == kLeaf && role[g.adj[g.start[v]]] == kCore) {
      slot[v] = 2 * core_pos[g.adj[g.start[v]]] + 1;
    }
  }
  std::vector<int> start(2 * static_cast<size_t>(cores) + 1, 0);
  for (int v = 0; v < n; ++v)
    if (slot[v] >= 0) ++start[slot[v] + 1];
  for (size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  std::vector<int> bucketed(static_cast<size_t>(start.back()));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int v = 0; v < n; ++v)
    if (slot[v] >= 0) bucketed[fill[slot[v]]++] = v;

  std::vector<int> order;
  order.reserve(static_cast<size_t>(n));
  for (int p = 0; p < cores; ++p) {
    for (int k = start[2 * p]; k < start[2 * p + 2]; ++k) {
      const int v = bucketed[k];
      if (role[v] == kHead)
        for (int e = g.start[v]; e < g.start[v + 1]; ++e)
          if (role[g.adj[e]] == kLeaf) order.push_back(g.adj[e]);
      order.push_back(v);
    }
    order.push_back(core_order[p]);
  }
  // Never worse than plain RCM by the symbolic estimate (a head joining distant parts of the core
  // would pull them into the front together); ties keep RCM, so that its plans do not change.
  watch.count(n);
  if (estimate(pattern, order, deadline_ns).flops < estimate(pattern, plain, deadline_ns).flops) return order;
  return plain;
}

SymbolicEstimate estimate(const Coordinates& p, const std::vector<int>& order, std::int64_t deadline_ns) {
  SymbolicEstimate est;
  const int n = p.n;
  if (n <= 0 || static_cast<int>(order.size()) != n) return est;
  Watch watch(deadline_ns);
  std::vector<int> pos(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) pos[order[k]] = k;
  std::vector<int> first(pos);  // first assembly step at which a variable is in the front
  for (int e = 0; e < p.nz; ++e) {
    const int i = p.row[e] - p.base, j = p.col[e] - p.base;
    if (i < 0 || i >= n || j < 0 || j >= n) continue;
    first[i] = std::min(first[i], pos[j]);
    first[j] = std::min(first[j], pos[i]);
  }
  watch.count(p.nz);
  std::vector<int> delta(static_cast<size_t>(n) + 1, 0);
  for (int v = 0; v < n; ++v) ++delta[first[v]], --delta[pos[v] + 1];
  int front = 0;
  for (int k = 0; k < n; ++k) {
    front += delta[k];
    est.max_front = std::max(est.max_front, front);
    est.reals += front;          // front - 1 entries of L and the pivot's D^-1
    est.ints += front + 3;       // row indices and the step's header
    est.flops += static_cast<double>(front) * front;
  }
  est.ints += 2 * static_cast<std::int64_t>(n) + 8;  // step table and header
  return est;
}

}  // namespace armplan::kkt
