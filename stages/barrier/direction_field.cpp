// The two-level direction field of paper 3.2: constrained, cotan-weighted
// [PP93] Laplacian smoothing with reprojection into the tangent plane, first
// on the sites' Delaunay graph, then on the surface triangulation.

#include "stages/barrier/direction_field.h"

#include "engine/core/errors.h"
#include "engine/system/interrupt.h"
#include "engine/core/tangent.h"

#include <Eigen/SparseCholesky>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>

namespace scales {
namespace {

//! cot of the angle at c in triangle (a, b, c); nullopt when degenerate.
std::optional<double> cot_at(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d u = a - c, v = b - c;
  const double cross = OpenMesh::cross(u, v).norm();
  if (!(cross > 1e-12 * u.norm() * v.norm())) return std::nullopt;
  return OpenMesh::dot(u, v) / cross;
}

//! Positive edge weights from accumulated cotans: raised to min_weight x the
//! mean positive weight; edges with no (valid) triangle get the mean.
int finish_weights(std::vector<double>& w, const std::vector<char>& has_triangle, double min_weight) {
  double sum = 0;
  size_t n = 0;
  for (size_t e = 0; e < w.size(); ++e)
    if (has_triangle[e] && w[e] > 0) {
      sum += w[e];
      ++n;
    }
  const double mean = n ? sum / n : 1.0;
  int fallback = 0;
  for (size_t e = 0; e < w.size(); ++e) {
    if (!has_triangle[e]) {
      w[e] = mean;
      ++fallback;
    } else {
      w[e] = std::max(w[e], min_weight * mean);
    }
  }
  return fallback;
}

//! A weighted undirected graph in compressed rows, both directions stored.
struct Graph {
  std::vector<int> offset;       // n + 1
  std::vector<int> neighbour;
  std::vector<double> weight;
  std::vector<std::array<int, 2>> edges;
  std::vector<double> edge_weight;
};

Graph make_graph(int n, std::vector<std::array<int, 2>> edges, std::vector<double> weights) {
  Graph g;
  g.offset.assign(n + 1, 0);
  for (const auto& e : edges) {
    ++g.offset[e[0] + 1];
    ++g.offset[e[1] + 1];
  }
  for (int i = 0; i < n; ++i) g.offset[i + 1] += g.offset[i];
  g.neighbour.resize(g.offset[n]);
  g.weight.resize(g.offset[n]);
  std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto [a, b] = edges[e];
    g.neighbour[fill[a]] = b;
    g.weight[fill[a]++] = weights[e];
    g.neighbour[fill[b]] = a;
    g.weight[fill[b]++] = weights[e];
  }
  g.edges = std::move(edges);
  g.edge_weight = std::move(weights);
  return g;
}

double dirichlet_energy(const Graph& g, const std::vector<Vec3d>& d) {
  // Serial sum in edge order: the same figure for any thread count.
  double e = 0;
  for (size_t k = 0; k < g.edges.size(); ++k)
    e += g.edge_weight[k] * (d[g.edges[k][0]] - d[g.edges[k][1]]).sqrnorm();
  return e;
}

//! How the step's linear system is solved: a sparse Cholesky (small graphs:
//! the sites) or preconditioned conjugate gradients (the surface, where
//! factorising costs ~1 s per step on the fish).
enum class LinearSolve { direct, iterative };

struct SmoothOutcome {
  int iterations = 0;
  bool converged = false;
};

//! The Dirichlet energy, summed in a fixed split of the edge list: the same
//! figure for any thread count (parallel_deterministic_reduce).
double dirichlet_energy_parallel(const Graph& g, const std::vector<Vec3d>& d) {
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<size_t>(0, g.edges.size(), 8192), 0.0,
      [&](const tbb::blocked_range<size_t>& r, double e) {
        for (size_t k = r.begin(); k != r.end(); ++k)
          e += g.edge_weight[k] * (d[g.edges[k][0]] - d[g.edges[k][1]]).sqrnorm();
        return e;
      },
      std::plus<double>());
}

//! A deterministic parallel sum over [0, m) of body(i) (a value per index,
//! added in index order within each block): the same split into blocks for
//! any thread count, so the same figure.
template <typename Body>
double deterministic_sum(int m, const Body& body) {
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<int>(0, m, 4096), 0.0,
      [&](const tbb::blocked_range<int>& r, double s) {
        for (int i = r.begin(); i != r.end(); ++i) s += body(i);
        return s;
      },
      std::plus<double>());
}

//! The coarse half of a two-level preconditioner (aggregation): the unknowns
//! are grouped by aggregate (on the surface, by Voronoi region: the sites of
//! level 1), the step's matrix H is summed over the groups into
//! Hc = R H R^T (R: 1 where a row belongs to a group), and a residual is
//! corrected by R^T Hc^-1 R r. Jacobi alone only smooths within a few edges
//! per iteration, so the surface field's low-frequency error (the whole
//! field turning a little, ~80 % of its vertices still moving each step)
//! took steps in proportion to the mesh's diameter; the groups' system
//! carries it across the surface in one solve, so the steps do not grow
//! with the mesh. Every sum runs in a fixed order: the same figures for any
//! thread count.
class CoarseCorrection {
public:
  using SpMat = Eigen::SparseMatrix<double>;

  //! \pre group[node] >= 0 for every unknown's node; slot_row as in conjugate_gradients.
  CoarseCorrection(const Graph& g, const std::vector<int>& node, const std::vector<int>& slot_row,
                   const std::vector<int>& group)
      : g_(g), node_(node), group_of_row_(node.size()) {
    // Groups numbered densely in the order of their ids: only those with unknowns.
    std::vector<int> dense;
    for (int i : node) {
      const int id = group[i];
      if (id >= static_cast<int>(dense.size())) dense.resize(id + 1, -1);
      dense[id] = 0;
    }
    int n_groups = 0;
    for (int& d : dense)
      if (d == 0) d = n_groups++;
    for (size_t r = 0; r < node.size(); ++r) group_of_row_[r] = dense[group[node[r]]];

    // Hc's lower triangle: per slot the index of the entry it adds to (-1: the
    // transposed twin, added by the other row), per row its group's diagonal.
    std::vector<Eigen::Triplet<double>> triplets;
    for (int c = 0; c < n_groups; ++c) triplets.emplace_back(c, c, 1.0);
    for (size_t r = 0; r < node.size(); ++r) {
      const int i = node[r];
      for (int k = g.offset[i]; k < g.offset[i + 1]; ++k)
        if (slot_row[k] >= 0 && group_of_row_[slot_row[k]] < group_of_row_[r])
          triplets.emplace_back(group_of_row_[r], group_of_row_[slot_row[k]], 1.0);
    }
    hc_.resize(n_groups, n_groups);
    hc_.setFromTriplets(triplets.begin(), triplets.end());
    auto entry = [&](int row, int col) {
      const int* begin = hc_.innerIndexPtr() + hc_.outerIndexPtr()[col];
      const int* end = hc_.innerIndexPtr() + hc_.outerIndexPtr()[col + 1];
      return static_cast<int>(std::lower_bound(begin, end, row) - hc_.innerIndexPtr());
    };
    slot_entry_.assign(g.neighbour.size(), -1);
    diag_entry_.resize(node.size());
    for (size_t r = 0; r < node.size(); ++r) {
      const int a = group_of_row_[r], i = node[r];
      diag_entry_[r] = entry(a, a);
      for (int k = g.offset[i]; k < g.offset[i + 1]; ++k) {
        if (slot_row[k] < 0) continue;
        const int b = group_of_row_[slot_row[k]];
        if (b <= a) slot_entry_[k] = entry(a, b);
      }
    }
    solver_.analyzePattern(hc_);
    coarse_rhs_.resize(n_groups);
  }

  //! Factorises Hc for H = diag + offdiag (as in conjugate_gradients). False
  //! when it is not positive definite: the solve then runs on Jacobi alone.
  bool factorize(const std::vector<double>& offdiag, const Eigen::VectorXd& diag) {
    std::fill(hc_.valuePtr(), hc_.valuePtr() + hc_.nonZeros(), 0.0);
    double* value = hc_.valuePtr();
    for (size_t r = 0; r < node_.size(); ++r) {
      value[diag_entry_[r]] += diag[r];
      const int i = node_[r];
      for (int k = g_.offset[i]; k < g_.offset[i + 1]; ++k)
        if (slot_entry_[k] >= 0) value[slot_entry_[k]] += offdiag[k];
    }
    solver_.factorize(hc_);
    ready_ = solver_.info() == Eigen::Success && solver_.vectorD().minCoeff() > 0;
    return ready_;
  }

  bool ready() const { return ready_; }

  //! y = Hc^-1 R r, per group; add y[group_of_row(r)] to row r's correction.
  const Eigen::VectorXd& solve(const Eigen::VectorXd& r) {
    coarse_rhs_.setZero();
    for (size_t k = 0; k < node_.size(); ++k) coarse_rhs_[group_of_row_[k]] += r[k];
    correction_ = solver_.solve(coarse_rhs_);
    return correction_;
  }
  int group_of_row(int r) const { return group_of_row_[r]; }

private:
  const Graph& g_;
  const std::vector<int>& node_;
  std::vector<int> group_of_row_, slot_entry_, diag_entry_;
  SpMat hc_;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower> solver_;
  Eigen::VectorXd coarse_rhs_, correction_;
  bool ready_ = false;
};

//! Preconditioned conjugate gradients on the step's matrix, stored as the
//! graph: y_r = diag_r x_r + sum_k offdiag[k] x[slot_row[k]] over row r's
//! slots (slot_row -1: a held neighbour, no unknown). The preconditioner is
//! Jacobi, plus `coarse`'s correction when it is given and factorised.
//! Starts from zero; the dot products are deterministic reductions, so the
//! result does not depend on the thread count. Stops at max_iterations, at
//! the relative residual `tolerance`, or (x then NaN) where the matrix shows
//! it is not positive definite. Returns the iterations taken.
int conjugate_gradients(const Graph& g, const std::vector<int>& node, const std::vector<int>& slot_row,
                        const std::vector<double>& offdiag, const Eigen::VectorXd& diag,
                        const Eigen::VectorXd& b, Eigen::VectorXd& x, int max_iterations, double tolerance,
                        CoarseCorrection* coarse) {
  const int m = static_cast<int>(b.size());
  //! Row r of the matrix times u.
  auto row_times = [&](const Eigen::VectorXd& u, int r) {
    const int i = node[r];
    double v = diag[r] * u[r];
    for (int k = g.offset[i]; k < g.offset[i + 1]; ++k)
      if (slot_row[k] >= 0) v += offdiag[k] * u[slot_row[k]];
    return v;
  };
  const bool two_level = coarse && coarse->ready();
  //! z = M^-1 r: Jacobi, plus the coarse correction when there is one; returns r.z.
  auto precondition = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    const Eigen::VectorXd* y = two_level ? &coarse->solve(r) : nullptr;
    return deterministic_sum(m, [&](int i) {
      z[i] = r[i] / diag[i] + (y ? (*y)[coarse->group_of_row(i)] : 0.0);
      return r[i] * z[i];
    });
  };
  x.setZero(m);
  Eigen::VectorXd r = b, z(m), q(m);
  double rz = precondition(r, z);
  Eigen::VectorXd p = z;
  double rr = deterministic_sum(m, [&](int i) { return r[i] * r[i]; });
  const double stop = tolerance * tolerance * deterministic_sum(m, [&](int i) { return b[i] * b[i]; });
  int it = 0;
  while (it < max_iterations && rr > stop) {
    throw_if_interrupted("field");
    const double pq = deterministic_sum(m, [&](int i) {
      q[i] = row_times(p, i);
      return p[i] * q[i];
    });
    if (!(pq > 0)) { x.setConstant(std::numeric_limits<double>::quiet_NaN()); return it; }  // not positive definite
    const double alpha = rz / pq;
    // The updates of x and r, and r.r, in one pass; then z and r.z.
    rr = deterministic_sum(m, [&](int i) {
      x[i] += alpha * p[i];
      r[i] -= alpha * q[i];
      return r[i] * r[i];
    });
    const double rz_next = precondition(r, z);
    const double beta = rz_next / rz;
    tbb::parallel_for(tbb::blocked_range<int>(0, m, 4096), [&](const tbb::blocked_range<int>& range) {
      for (int i = range.begin(); i != range.end(); ++i) p[i] = z[i] + beta * p[i];
    });
    rz = rz_next;
    ++it;
  }
  return it;
}

//! The unknowns of smooth: per node its row (-1: held, or without a
//! neighbour), per row its node, in node order.
void number_unknowns(const Graph& g, const std::vector<char>& held, int n, std::vector<int>& row,
                     std::vector<int>& node) {
  row.assign(n, -1);
  for (int i = 0; i < n; ++i)
    if (!held[i] && g.offset[i] != g.offset[i + 1]) {
      row[i] = static_cast<int>(node.size());
      node.push_back(i);
    }
}

//! The Newton iteration of smooth on one field (see smooth for the method):
//! the matrix's storage, set up once, then per step assemble(), solve() and a
//! line search along the solution (descend()). run() lists the steps.
class NewtonSmoother {
public:
  using SpMat = Eigen::SparseMatrix<double>;

  //! \pre row and node from number_unknowns, node not empty.
  //! `group` (iterative only; may be null): per node its aggregate for the
  //! coarse correction (CoarseCorrection), >= 0 for every unknown.
  NewtonSmoother(const Graph& g, const std::vector<Vec3d>& normals, std::vector<Vec3d>& dir,
                 const FieldParams& params, LinearSolve how, std::vector<int> row, std::vector<int> node,
                 const std::vector<int>* group)
      : g_(g), normals_(normals), dir_(dir), params_(params), how_(how),
        n_(static_cast<int>(dir.size())), m_(static_cast<int>(node.size())),
        row_(std::move(row)), node_(std::move(node)),
        h_(m_, m_), slot_value_(g.neighbour.size(), -1), diag_value_(m_), slot_row_(g.neighbour.size()),
        offdiag_(how == LinearSolve::iterative ? g.neighbour.size() : 0), t_(n_), trial_(n_), rhs_(m_),
        delta_(m_), weight_sum_(m_), weight_dot_(m_), diag_(m_) {
    if (how_ == LinearSolve::direct) {
      index_lower_triangle();
      solver_.analyzePattern(h_);
    }
    // The iterative solve reads the matrix off the graph: per slot, the row of
    // its neighbour's unknown and the off-diagonal entry.
    for (size_t k = 0; k < g_.neighbour.size(); ++k) slot_row_[k] = row_[g_.neighbour[k]];
    if (how_ == LinearSolve::iterative && group) coarse_.emplace(g_, node_, slot_row_, *group);
  }

  //! Steps until the largest rotation is below params.tolerance (or, for the
  //! iterative solve, the energy settles), no step lowers the energy, or
  //! params.iterations steps. dir holds the last accepted field.
  SmoothOutcome run() {
    SmoothOutcome out;
    double energy = dirichlet_energy_parallel(g_, dir_);
    double lambda = how_ == LinearSolve::direct ? params_.damping : std::max(params_.initial_damping, params_.damping);
    for (int it = 0; it < params_.iterations; ++it) {
      throw_if_interrupted("field");
      assemble();
      double energy_trial = energy, max_angle = 0;
      if (!descend(lambda, energy, energy_trial, max_angle)) break;  // no descent: stop unconverged
      dir_.swap(trial_);
      const double energy_before_step = energy;
      energy = energy_trial;
      out.iterations = it + 1;
      lambda = std::max(lambda * 0.25, params_.damping);
      const bool energy_settled =
          how_ == LinearSolve::iterative && energy_before_step - energy <= params_.energy_tolerance * energy;
      if (max_angle < params_.tolerance || energy_settled) {
        out.converged = true;
        break;
      }
    }
    return out;
  }

private:
  //! Direct solve: h_ gets the pattern of H's lower triangle (diagonal
  //! included), slot_value_[k] the index of graph slot k's entry in it (i -> j
  //! with row[j] < row[i]; -1 otherwise), diag_value_[r] the diagonal's
  //! (first in its column).
  void index_lower_triangle() {
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(g_.neighbour.size() / 2 + m_);
    for (int r = 0; r < m_; ++r) {
      triplets.emplace_back(r, r, 1.0);
      const int i = node_[r];
      for (int k = g_.offset[i]; k < g_.offset[i + 1]; ++k) {
        const int c = row_[g_.neighbour[k]];
        if (c >= 0 && c < r) triplets.emplace_back(r, c, 1.0);
      }
    }
    h_.setFromTriplets(triplets.begin(), triplets.end());
    for (int r = 0; r < m_; ++r) {
      const int i = node_[r];
      for (int k = g_.offset[i]; k < g_.offset[i + 1]; ++k) {
        const int c = row_[g_.neighbour[k]];
        if (c < 0 || c >= r) continue;
        const int* begin = h_.innerIndexPtr() + h_.outerIndexPtr()[c];
        const int* end = h_.innerIndexPtr() + h_.outerIndexPtr()[c + 1];
        slot_value_[k] = static_cast<int>(std::lower_bound(begin, end, r) - h_.innerIndexPtr());
      }
    }
    for (int c = 0; c < m_; ++c) diag_value_[c] = h_.outerIndexPtr()[c];
  }

  //! For the current dir: t_ = n x d per unknown, and per row r its weight
  //! sum, sum w_ij d_i.d_j, the residual rhs_ and H's off-diagonal entries
  //! (into h_ or offdiag_). Every entry of row r is written by row r's task
  //! only: no race, and a fixed order of sums.
  void assemble() {
    if (how_ == LinearSolve::direct) std::fill(h_.valuePtr(), h_.valuePtr() + h_.nonZeros(), 0.0);
    tbb::parallel_for(tbb::blocked_range<int>(0, m_, 2048), [&](const tbb::blocked_range<int>& range) {
      for (int r = range.begin(); r != range.end(); ++r) t_[node_[r]] = OpenMesh::cross(normals_[node_[r]], dir_[node_[r]]);
    });
    tbb::parallel_for(tbb::blocked_range<int>(0, m_, 2048), [&](const tbb::blocked_range<int>& range) {
      for (int r = range.begin(); r != range.end(); ++r) {
        const int i = node_[r];
        double wsum = 0, wdot = 0, b = 0;
        for (int k = g_.offset[i]; k < g_.offset[i + 1]; ++k) {
          const int j = g_.neighbour[k];
          wsum += g_.weight[k];
          wdot += g_.weight[k] * OpenMesh::dot(dir_[i], dir_[j]);
          b += g_.weight[k] * OpenMesh::dot(dir_[j], t_[i]);
          if (slot_row_[k] < 0) continue;
          const double hij = -g_.weight[k] * OpenMesh::dot(t_[i], t_[j]);
          if (how_ == LinearSolve::iterative) offdiag_[k] = hij;
          else if (slot_value_[k] >= 0) h_.valuePtr()[slot_value_[k]] += hij;
        }
        weight_sum_[r] = wsum;
        weight_dot_[r] = wdot;
        rhs_[r] = b;
      }
    });
  }

  //! delta_ = H^-1 rhs_ with Newton's diagonal or Gauss-Newton's, plus
  //! lambda times the weight sum. False when H is not positive definite or
  //! delta_ is not finite.
  bool solve(bool newton, double lambda) {
    for (int r = 0; r < m_; ++r)
      diag_[r] = (newton ? weight_dot_[r] : weight_sum_[r]) + lambda * weight_sum_[r];
    if (how_ == LinearSolve::iterative) {
      if (coarse_) coarse_->factorize(offdiag_, diag_);
      conjugate_gradients(g_, node_, slot_row_, offdiag_, diag_, rhs_, delta_, params_.cg_iterations,
                          params_.cg_tolerance, coarse_ ? &*coarse_ : nullptr);
      return delta_.allFinite();
    }
    for (int r = 0; r < m_; ++r) h_.valuePtr()[diag_value_[r]] = diag_[r];
    solver_.factorize(h_);
    if (solver_.info() != Eigen::Success || !(solver_.vectorD().minCoeff() > 0)) return false;
    delta_ = solver_.solve(rhs_);
    return delta_.allFinite();
  }

  //! trial_: every free direction turned by s delta_i in its tangent plane
  //! (d cos + t sin, reprojected and renormalised so that rounding never
  //! drifts off the plane), held ones copied. Returns its energy; max_angle
  //! gets the largest rotation.
  double try_step(double s, double& max_angle) {
    max_angle = tbb::parallel_deterministic_reduce(
        tbb::blocked_range<int>(0, n_, 2048), 0.0,
        [&](const tbb::blocked_range<int>& range, double local) {
          for (int i = range.begin(); i != range.end(); ++i) {
            if (row_[i] < 0) {
              trial_[i] = dir_[i];
              continue;
            }
            const double a = s * delta_[row_[i]];
            const Vec3d v = tangent_unit(std::cos(a) * dir_[i] + std::sin(a) * t_[i], normals_[i]);
            trial_[i] = v.sqrnorm() > 0 ? v : dir_[i];
            local = std::max(local, std::abs(a));
          }
          return local;
        },
        [](double a, double b) { return std::max(a, b); });
    return dirichlet_energy_parallel(g_, trial_);
  }

  //! One step from the assembled system. Direct solve: Newton's matrix
  //! (quadratic convergence near the solution) with Levenberg-Marquardt
  //! damping mu W where it is not positive definite or its step does not
  //! lower the energy: mu starts where the last step's ended (a quarter of
  //! it) and grows x8 from 1e-3 up to 2, where the matrix is diagonally
  //! dominant. Far from the solution the field sits near saddles (singularities
  //! about to meet), where Gauss-Newton's diagonal, W in every row, crawls
  //! (~0.005 rad a step for hundreds of steps on 18k sites). Gauss-Newton
  //! (always positive definite) is the last resort, and the iterative solve's
  //! only matrix (CG needs a positive definite one). Each step is halved up
  //! to 30 times until the energy does not rise beyond the rounding noise of
  //! its sum. True when a step was accepted: trial_ holds it, energy_trial
  //! its energy, max_angle its largest rotation.
  bool descend(double lambda, double energy, double& energy_trial, double& max_angle) {
    constexpr double noise = 1e-12, first_mu = 1e-3, last_mu = 2.0;
    bool accepted = false;
    auto line_search = [&] {
      double s = 1.0;
      for (int halving = 0; halving < 30 && !accepted; ++halving, s *= 0.5) {
        energy_trial = try_step(s, max_angle);
        accepted = energy_trial <= energy * (1 + noise);
      }
    };
    if (how_ == LinearSolve::direct) {
      double mu = mu_;
      while (!accepted && mu <= last_mu) {
        if (solve(true, lambda + mu)) line_search();
        if (!accepted) mu = mu > 0 ? 8 * mu : first_mu;
      }
      mu_ = accepted && mu >= 4 * first_mu ? mu / 4 : 0.0;
      if (!accepted) mu_ = last_mu;
    }
    if (!accepted && solve(false, lambda)) line_search();
    return accepted;
  }

  const Graph& g_;
  const std::vector<Vec3d>& normals_;
  std::vector<Vec3d>& dir_;
  const FieldParams& params_;
  const LinearSolve how_;
  const int n_, m_;                      // nodes, unknowns
  const std::vector<int> row_, node_;    // node -> unknown (-1: none), unknown -> node
  SpMat h_;                              // direct: H's lower triangle
  std::vector<int> slot_value_, diag_value_;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower> solver_;
  std::vector<int> slot_row_;            // per graph slot: its neighbour's unknown
  std::vector<double> offdiag_;          // iterative: per graph slot, H's entry
  std::optional<CoarseCorrection> coarse_;  // iterative with groups: the two-level preconditioner
  double mu_ = 0;                        // direct: the Levenberg-Marquardt damping to start from
  std::vector<Vec3d> t_, trial_;         // per node: n x d; the trial field
  Eigen::VectorXd rhs_, delta_, weight_sum_, weight_dot_, diag_;
};

//! The constrained smoothing of paper 3.2 run to its limit. The paper's step
//! (each free node takes the cotan-weighted mean of its neighbours, reprojected
//! into its tangent plane and renormalised, held nodes fixed) is a fixed-point
//! iteration whose limit is a critical point of the Dirichlet energy
//! E = sum w_ij |d_i - d_j|^2 over unit tangent fields: there the mean is
//! parallel to d_i, i.e. its component along t_i = n_i x d_i vanishes. Taken
//! literally (Jacobi) it contracts by 1 - O(1/diameter^2) per step: thousands
//! of steps on the fish, and a max-change-per-step test of 1e-6 is met long
//! before (or never) the field is converged. Instead each step is a Newton
//! step on the rotation angles theta_i (d_i -> d_i cos + t_i sin):
//!   H_ii = sum_j w_ij d_i.d_j (+ lambda W_i),  H_ij = -w_ij t_i.t_j,
//!   r_i = sum_j w_ij d_j.t_i  (= -dE/dtheta_i / 2),  H delta = r,
//! damped by mu W_i (W_i = sum_j w_ij, Levenberg-Marquardt) where Newton's
//! matrix is indefinite (near singularities) or its step fails, with the
//! Gauss-Newton diagonal W_i (always positive definite) as the last resort;
//! the step halves until E does not rise beyond rounding noise. Held nodes never
//! change. `direct`: sparse Cholesky (ordering and symbolic factorisation
//! once); `iterative`: preconditioned CG, Gauss-Newton only, with a coarse
//! correction over `group` (per node, its aggregate) when given. Every
//! reduction is deterministic, so the result does not depend on the thread
//! count.
SmoothOutcome smooth(const Graph& g, const std::vector<Vec3d>& normals, const std::vector<char>& held,
                     std::vector<Vec3d>& dir, const FieldParams& params, LinearSolve how,
                     const std::vector<int>* group = nullptr) {
  std::vector<int> row, node;
  number_unknowns(g, held, static_cast<int>(dir.size()), row, node);
  if (node.empty()) return SmoothOutcome{0, true};
  return NewtonSmoother(g, normals, dir, params, how, std::move(row), std::move(node), group).run();
}

//! A coarser graph of the first level: its nodes the aggregates of the fine
//! nodes, its normals and directions their members' (normalised sums), held
//! where a member is held (then the held members' direction).
struct CoarseGraph {
  Graph graph;
  std::vector<int> aggregate;  //!< per fine node
  std::vector<Vec3d> normals, dir;
  std::vector<char> held;
};

//! Aggregates the nodes of g: in node order, a node whose neighbours are all
//! free of any aggregate starts one with them; then every node left joins
//! the aggregate of its heaviest neighbour (the first of equal ones), a node
//! with no neighbour its own. Serial and in a fixed order: deterministic.
CoarseGraph coarsen(const Graph& g, const std::vector<Vec3d>& normals, const std::vector<Vec3d>& dir,
                    const std::vector<char>& held) {
  const int n = static_cast<int>(dir.size());
  CoarseGraph c;
  c.aggregate.assign(n, -1);
  int count = 0;
  for (int i = 0; i < n; ++i) {
    if (c.aggregate[i] >= 0) continue;
    bool free = true;
    for (int k = g.offset[i]; k < g.offset[i + 1] && free; ++k) free = c.aggregate[g.neighbour[k]] < 0;
    if (!free) continue;
    c.aggregate[i] = count;
    for (int k = g.offset[i]; k < g.offset[i + 1]; ++k) c.aggregate[g.neighbour[k]] = count;
    ++count;
  }
  const std::vector<int> first_pass = c.aggregate;
  for (int i = 0; i < n; ++i) {
    if (c.aggregate[i] >= 0) continue;
    int best = -1;
    double best_weight = -1;
    for (int k = g.offset[i]; k < g.offset[i + 1]; ++k)
      if (first_pass[g.neighbour[k]] >= 0 && g.weight[k] > best_weight) {
        best_weight = g.weight[k];
        best = first_pass[g.neighbour[k]];
      }
    c.aggregate[i] = best >= 0 ? best : count++;
  }

  // Members' sums: normals, directions, and the held members' directions.
  c.normals.assign(count, Vec3d(0, 0, 0));
  std::vector<Vec3d> free_sum(count, Vec3d(0, 0, 0)), held_sum(count, Vec3d(0, 0, 0));
  std::vector<int> first(count, -1), first_held(count, -1);
  c.held.assign(count, 0);
  for (int i = 0; i < n; ++i) {
    const int a = c.aggregate[i];
    c.normals[a] += normals[i];
    if (first[a] < 0) first[a] = i;
    if (held[i]) {
      held_sum[a] += dir[i];
      if (first_held[a] < 0) first_held[a] = i;
      c.held[a] = 1;
    } else {
      free_sum[a] += dir[i];
    }
  }
  c.dir.resize(count);
  for (int a = 0; a < count; ++a) {
    const double len = c.normals[a].norm();
    c.normals[a] = len > 0 ? c.normals[a] / len : normals[first[a]];
    const Vec3d& sum = c.held[a] ? held_sum[a] : free_sum[a];
    Vec3d d = tangent_unit(sum, c.normals[a]);
    if (d.sqrnorm() == 0) d = tangent_unit(dir[c.held[a] ? first_held[a] : first[a]], c.normals[a]);
    if (d.sqrnorm() == 0) d = any_tangent(c.normals[a]);
    c.dir[a] = d;
  }

  // Edges between aggregates, their weights summed in edge order.
  std::vector<std::pair<std::array<int, 2>, double>> between;
  between.reserve(g.edges.size());
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const int a = c.aggregate[g.edges[e][0]], b = c.aggregate[g.edges[e][1]];
    if (a != b) between.push_back({{std::min(a, b), std::max(a, b)}, g.edge_weight[e]});
  }
  std::stable_sort(between.begin(), between.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::array<int, 2>> edges;
  std::vector<double> weights;
  for (const auto& [key, w] : between) {
    if (!edges.empty() && edges.back() == key) {
      weights.back() += w;
    } else {
      edges.push_back(key);
      weights.push_back(w);
    }
  }
  c.graph = make_graph(count, std::move(edges), std::move(weights));
  return c;
}

//! The first level's smoothing, coarse to fine (see smooth_site_directions):
//! a graph of more than params.coarsest_sites unknowns starts each free node
//! from its aggregate's solution, projected into its tangent plane.
SmoothOutcome smooth_coarse_to_fine(const Graph& g, const std::vector<Vec3d>& normals,
                                    const std::vector<char>& held, std::vector<Vec3d>& dir,
                                    const FieldParams& params, FieldResult& result) {
  const int n = static_cast<int>(dir.size());
  const int free_nodes = static_cast<int>(std::count(held.begin(), held.end(), 0));
  if (params.coarsest_sites > 0 && free_nodes > params.coarsest_sites) {
    CoarseGraph c = coarsen(g, normals, dir, held);
    // A graph that hardly shrinks (few edges) gains nothing from a level.
    if (4 * static_cast<int>(c.dir.size()) < 3 * n) {
      const SmoothOutcome coarse = smooth_coarse_to_fine(c.graph, c.normals, c.held, c.dir, params, result);
      ++result.coarse_levels;
      result.coarse_iterations += coarse.iterations;
      for (int i = 0; i < n; ++i) {
        if (held[i]) continue;
        const Vec3d d = tangent_unit(c.dir[c.aggregate[i]], normals[i]);
        if (d.sqrnorm() > 0) dir[i] = d;
      }
    }
  }
  return smooth(g, normals, held, dir, params, LinearSolve::direct);
}


}  // namespace

FieldResult smooth_site_directions(std::vector<Site>& sites, const SiteGraph& graph,
                                   const FieldParams& params) {
  const int n = static_cast<int>(sites.size());
  auto check = [&](int id, const std::string& what) {
    if (id < 0 || id >= n)
      throw InvalidInput("site graph: " + what + " names site " + std::to_string(id) + " of " +
                         std::to_string(n));
  };

  // The edge set: the graph's edges and every triangle side, each once.
  std::vector<std::array<int, 2>> edges;
  edges.reserve(graph.edges.size() + 3 * graph.triangles.size());
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    auto [a, b] = graph.edges[e];
    check(a, "edge " + std::to_string(e));
    check(b, "edge " + std::to_string(e));
    if (a == b) continue;
    edges.push_back({std::min(a, b), std::max(a, b)});
  }
  for (size_t t = 0; t < graph.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = graph.triangles[t][k], b = graph.triangles[t][(k + 1) % 3];
      check(a, "triangle " + std::to_string(t));
      if (a != b) edges.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());

  // Cotan weights: each triangle adds cot(angle)/2 to the side opposite the angle.
  std::vector<double> w(edges.size(), 0.0);
  std::vector<char> has_triangle(edges.size(), 0);
  auto edge_index = [&](int a, int b) {
    const std::array<int, 2> key{std::min(a, b), std::max(a, b)};
    return std::lower_bound(edges.begin(), edges.end(), key) - edges.begin();
  };
  for (const auto& tri : graph.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3], c = tri[(k + 2) % 3];
      if (a == b || b == c || a == c) break;
      const auto cot = cot_at(sites[a].position, sites[b].position, sites[c].position);
      if (!cot) continue;
      const auto e = edge_index(a, b);
      w[e] += 0.5 * *cot;
      has_triangle[e] = 1;
    }
  FieldResult result;
  result.fallback_edges = finish_weights(w, has_triangle, params.min_weight);
  const Graph g = make_graph(n, std::move(edges), std::move(w));

  std::vector<Vec3d> dir(n), normals(n);
  std::vector<char> held(n, 0);
  for (int i = 0; i < n; ++i) {
    dir[i] = sites[i].frame.ox;
    normals[i] = sites[i].frame.oz;
    held[i] = sites[i].lateral ? 1 : 0;
  }
  result.energy_before = dirichlet_energy(g, dir);
  const SmoothOutcome o = smooth_coarse_to_fine(g, normals, held, dir, params, result);
  result.iterations = o.iterations;
  result.converged = o.converged;
  result.energy_after = dirichlet_energy(g, dir);

  for (int i = 0; i < n; ++i) {
    if (sites[i].lateral) continue;
    Vec3d ox = tangent_unit(dir[i], normals[i]);
    if (ox.sqrnorm() == 0) ox = any_tangent(normals[i]);
    sites[i].frame.ox = ox;
    sites[i].frame.oy = OpenMesh::cross(normals[i], ox);
  }
  return result;
}

SurfaceField smooth_surface_field(const TriMesh& surface, const std::vector<Vec3d>& vertex_normals,
                                  const std::vector<int>& vertex_site, const std::vector<Site>& sites,
                                  const std::vector<int>& held_vertices, const FieldParams& params,
                                  const std::vector<Vec3d>& held_directions) {
  const int nv = static_cast<int>(surface.n_vertices());
  if (static_cast<int>(vertex_site.size()) != nv)
    throw InvalidInput("surface field: " + std::to_string(vertex_site.size()) +
                       " vertex sites for " + std::to_string(nv) + " vertices");
  if (static_cast<int>(vertex_normals.size()) != nv)
    throw InvalidInput("surface field: " + std::to_string(vertex_normals.size()) +
                       " vertex normals for " + std::to_string(nv) + " vertices");
  if (!held_directions.empty() && held_directions.size() != held_vertices.size())
    throw InvalidInput("surface field: " + std::to_string(held_directions.size()) +
                       " held directions for " + std::to_string(held_vertices.size()) +
                       " held vertices");
  for (int v = 0; v < nv; ++v)
    if (vertex_site[v] >= static_cast<int>(sites.size()))
      throw InvalidInput("surface field: vertex " + std::to_string(v) + " names site " +
                         std::to_string(vertex_site[v]) + " of " + std::to_string(sites.size()));

  // A vertex without a face of any area has no normal: +z, as good as any
  // (the normals are copied only when one is missing).
  std::vector<Vec3d> patched;
  const auto missing = [](const Vec3d& n) { return !(n.sqrnorm() > 0); };
  if (std::any_of(vertex_normals.begin(), vertex_normals.end(), missing)) {
    patched = vertex_normals;
    for (Vec3d& n : patched)
      if (missing(n)) n = Vec3d(0, 0, 1);
  }
  const std::vector<Vec3d>& normals = patched.empty() ? vertex_normals : patched;
  auto active = [&](int v) { return vertex_site[v] >= 0; };

  // Edges between taking-part vertices, with cotan weights from all their faces.
  std::vector<int> edge_slot(surface.n_edges(), -1);
  std::vector<std::array<int, 2>> edges;
  for (auto e : surface.edges()) {
    const auto h = surface.halfedge_handle(e, 0);
    const int a = surface.from_vertex_handle(h).idx(), b = surface.to_vertex_handle(h).idx();
    if (!active(a) || !active(b)) continue;
    edge_slot[e.idx()] = static_cast<int>(edges.size());
    edges.push_back({std::min(a, b), std::max(a, b)});
  }
  // Per edge, its (at most two) faces' cotans: a sum of two terms does not
  // depend on their order, so the edges are done in parallel.
  std::vector<double> w(edges.size(), 0.0);
  std::vector<char> has_triangle(edges.size(), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, static_cast<int>(surface.n_edges()), 4096), [&](const auto& range) {
    for (int e = range.begin(); e != range.end(); ++e) {
      const int slot = edge_slot[e];
      if (slot < 0) continue;
      for (int side = 0; side < 2; ++side) {
        const auto h = surface.halfedge_handle(EdgeHandle(e), side);
        if (!surface.face_handle(h).is_valid()) continue;
        const auto cot = cot_at(surface.point(surface.from_vertex_handle(h)),
                                surface.point(surface.to_vertex_handle(h)),
                                surface.point(surface.to_vertex_handle(surface.next_halfedge_handle(h))));
        if (!cot) continue;
        w[slot] += 0.5 * *cot;
        has_triangle[slot] = 1;
      }
    }
  });
  finish_weights(w, has_triangle, params.min_weight);
  const Graph g = make_graph(nv, std::move(edges), std::move(w));

  // Initial field: each vertex inherits its Voronoi site's direction.
  std::vector<Vec3d> dir(nv, Vec3d(0, 0, 0));
  for (int v = 0; v < nv; ++v) {
    if (!active(v)) continue;
    dir[v] = tangent_unit(sites[vertex_site[v]].frame.ox, normals[v]);
    if (dir[v].sqrnorm() == 0) dir[v] = any_tangent(normals[v]);
  }
  std::vector<char> held(nv, 0);
  for (size_t i = 0; i < held_vertices.size(); ++i) {
    const int v = held_vertices[i];
    if (v < 0 || v >= nv)
      throw InvalidInput("surface field: held vertex " + std::to_string(v) + " of " + std::to_string(nv));
    if (!active(v)) continue;  // outside the growth region: takes no part
    held[v] = 1;
    if (!held_directions.empty()) {
      const Vec3d t = tangent_unit(held_directions[i], normals[v]);
      if (t.sqrnorm() > 0) dir[v] = t;
    }
  }
  // Inactive vertices have no edges, so they keep the zero vector.

  SurfaceField field;
  field.energy_before = dirichlet_energy(g, dir);
  // The coarse level of the solve: the Voronoi regions of the sites.
  const SmoothOutcome o = smooth(g, normals, held, dir, params, LinearSolve::iterative,
                                 params.coarse_correction ? &vertex_site : nullptr);
  field.iterations = o.iterations;
  field.converged = o.converged;
  field.energy_after = dirichlet_energy(g, dir);
  field.directions = std::move(dir);
  return field;
}

}  // namespace scales
