// Classical task priority: the pseudoinverse and null-space recursion of Solanes 2018, eq. 7-8,
// the engine of wbc.solvers.nullspace.NullspaceSolver.
//
//   x_i = x_{i-1} + (A_i N_{i-1})^+ (b_i - A_i x_{i-1}),          (eq. 7)
//   N_i = N_{i-1} - (A_i N_{i-1})^+ (A_i N_{i-1}),                (eq. 8)
//
// with x_0 = 0 and N_0 = I, over the equality rows of each group in priority order: the hard rows
// (the dynamics of the torque formulation) first, then each level. A level's rows are weighted by
// sqrt(w) (the least squares of W^(1/2) (A x - b)). The pseudoinverse is truncated: singular
// values s <= singular_value_tolerance (absolute) are dropped; the rank of A_i N_{i-1} is the
// number kept. The last group's projector is not computed (nothing uses it).
//
// The SVDs are one-sided (Hestenes) Jacobi sweeps written here, for the small matrices of a tick
// (a few rows, n up to 2 nv columns), where LAPACK's per-call cost dominates. A solver object
// holds its buffers: after the first calls with the largest levels, a solve allocates nothing.
//
// Rows with a NaN or an infinity in A or b are refused before any factorisation: solve() reports
// the first group holding such rows and which they are, and computes nothing.
//
// No Pinocchio here (the translation unit compiles fast); Eigen only.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <vector>

namespace wbc {

// The equality rows A x = b of one group: A row-major (rows, n), b (rows,), w (rows,) the row
// weights [-], or nullptr for unweighted rows (the hard group).
struct EqualityRows {
  const double* A = nullptr;
  const double* b = nullptr;
  const double* w = nullptr;
  std::size_t rows = 0;
};

// The first group (index in the solve's list) whose rows hold a NaN or an infinity in A or b,
// and those rows (increasing).
struct NonFiniteRows {
  std::size_t group = 0;
  std::vector<std::size_t> rows;
};

// The Jacobi sweeps of one group's SVD did not converge (the solve is abandoned).
class SvdNotConverged : public std::runtime_error {
 public:
  explicit SvdNotConverged(std::size_t group);
  std::size_t group;
};

// One-sided (Hestenes) Jacobi on the `count` rows (each `length` long, count <= length) of the
// row-major R: R_in = Q R_out with R_out's rows pairwise orthogonal; norms2 (count) holds their
// squared norms (the singular values squared) and Q (count, count) the rotations. Returns false
// if the sweeps did not converge.
bool orthogonalise_rows(double* R, std::size_t count, std::size_t length, double* Q,
                        double* norms2);

// The min(m, n) singular values of the row-major A (m, n) into s, largest first (the same Jacobi
// sweeps). Returns false if they did not converge.
bool singular_values(const double* A, std::size_t m, std::size_t n, double* s);

class NullspaceCore {
 public:
  // n: the number of unknowns; singular_value_tolerance: singular values s <= this are dropped
  // from each pseudoinverse (> 0).
  NullspaceCore(std::size_t n, double singular_value_tolerance);

  std::size_t n() const { return n_; }
  double singular_value_tolerance() const { return tol_; }

  // The recursion over groups[0..count) in priority order. Returns false, with `bad` filled and
  // nothing else written, if a group holds a non-finite row; otherwise writes x (n) and
  // ranks (count), the rank of A_i N_{i-1} per group (0 for a group without rows), and returns
  // true. Throws SvdNotConverged.
  bool solve(const EqualityRows* groups, std::size_t count, double* x, std::size_t* ranks,
             NonFiniteRows& bad);

 private:
  std::size_t n_;
  double tol_;
  // Buffers (row-major), grown to the largest group met: N (n, n); the weighted rows A (m, n)
  // and b (m,); A N (m, n); the rows the Jacobi sweeps orthogonalise (min(m, n), max(m, n)) and
  // their rotations (min(m, n), min(m, n)) and squared norms; the residual b - A x (m,); the kept
  // right singular vectors (rank, n) and their coefficients (rank,).
  std::vector<double> N_, A_, b_, AN_, R_, Q_, norms2_, residual_, V_, coef_;
};

}  // namespace wbc
