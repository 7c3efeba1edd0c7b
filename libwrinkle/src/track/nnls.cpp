// Lawson-Hanson active-set NNLS (Lawson & Hanson 1974, ch. 23) in Gram form, with
// the bounded-variable extension (Stark & Parker 1995) for an upper bound.
#include "wrinkle/track/nnls.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string NnlsResult::report() const {
    std::ostringstream os;
    os << "nnls: " << (converged ? "converged" : "NOT converged") << " after " << iterations << " solves, "
       << freeCount << " of " << x.size() << " free";
    return os.str();
}

namespace {

enum State : char { kLower = 0, kFree = 1, kUpper = 2 };

// Solves G_FF z_F = h_F - G_FB x_B for the free set; other entries of z copy x.
bool solveFree(const Eigen::MatrixXd& G, const Eigen::VectorXd& h, const Eigen::VectorXd& x,
               const std::vector<char>& state, Eigen::VectorXd& z) {
    const int n = static_cast<int>(x.size());
    std::vector<int> F;
    for (int i = 0; i < n; ++i)
        if (state[i] == kFree) F.push_back(i);
    z = x;
    if (F.empty()) return true;
    const int f = static_cast<int>(F.size());
    Eigen::MatrixXd Gff(f, f);
    Eigen::VectorXd rhs(f);
    for (int a = 0; a < f; ++a) {
        double s = h[F[a]];
        for (int j = 0; j < n; ++j)
            if (state[j] != kFree && x[j] != 0.0) s -= G(F[a], j) * x[j];
        rhs[a] = s;
        for (int c = 0; c < f; ++c) Gff(a, c) = G(F[a], F[c]);
    }
    // Cholesky without pivoting, unblocked: 6.4 us for 57 free weights against 10 us for the
    // pivoting LDLT and 16 us for Eigen::LLT's blocked path (microbenchmark, -O3 SSE2), at
    // about 20 solves per tracked frame. Gff is a Gram plus the ridge, so positive definite;
    // where rounding says otherwise (a pivot <= 0), the LDLT as before.
    Eigen::VectorXd zf;
    Eigen::MatrixXd L = Gff;
    if (Eigen::internal::llt_inplace<double, Eigen::Lower>::unblocked(L) < 0) {
        zf = L.triangularView<Eigen::Lower>().solve(rhs);
        L.triangularView<Eigen::Lower>().transpose().solveInPlace(zf);
    }
    if (zf.size() != f || !zf.allFinite()) {
        const Eigen::LDLT<Eigen::MatrixXd> ldlt(Gff);
        zf = ldlt.solve(rhs);
        if (ldlt.info() != Eigen::Success || !zf.allFinite()) return false;
    }
    for (int a = 0; a < f; ++a) z[F[a]] = zf[a];
    return true;
}

}  // namespace

NnlsResult solveNnlsGram(const Eigen::MatrixXd& G, const Eigen::VectorXd& h, const NnlsOptions& o,
                         const Eigen::VectorXd& warm) {
    const int n = static_cast<int>(h.size());
    if (G.rows() != n || G.cols() != n) throw InvalidInputError("nnls: G must be n x n with n = h.size()");
    if (warm.size() != 0 && warm.size() != n) throw InvalidInputError("nnls: warm start has the wrong size");
    if (!G.allFinite() || !h.allFinite()) throw InvalidInputError("nnls: non-finite input");
    if (!(o.upperBound > 0)) throw InvalidInputError("nnls: upperBound must be > 0");
    const double ub = o.upperBound;
    const bool bounded = std::isfinite(ub);
    const int maxIter = o.maxIterations > 0 ? o.maxIterations : 5 * n + 20;
    const double scale = std::max(1e-300, G.diagonal().cwiseAbs().maxCoeff());

    NnlsResult res;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    std::vector<char> state(n, kLower);
    bool haveFree = false;
    if (warm.size() == n) {
        for (int i = 0; i < n; ++i) {
            const double v = std::isfinite(warm[i]) ? warm[i] : 0.0;
            if (v <= 0) x[i] = 0, state[i] = kLower;
            else if (bounded && v >= ub) x[i] = ub, state[i] = kUpper;
            else x[i] = v, state[i] = kFree, haveFree = true;
        }
    }
    Eigen::VectorXd z;
    int justAdded = -1;
    bool skipOuter = haveFree;  // a warm start solves its free set before testing optimality
    while (res.iterations < maxIter) {
        if (!skipOuter) {
            // Outer step: the bound variable whose gradient most wants to move inwards.
            const Eigen::VectorXd w = h - G * x;  // = -gradient
            const double tol = o.tolerance * scale * std::max(1.0, x.cwiseAbs().maxCoeff());
            int best = -1;
            double bestV = tol;
            for (int i = 0; i < n; ++i) {
                const double v = state[i] == kLower ? w[i] : state[i] == kUpper ? -w[i] : 0.0;
                if (v > bestV && i != justAdded) bestV = v, best = i;
            }
            if (best < 0) {
                res.converged = true;
                break;
            }
            state[best] = kFree;
            justAdded = best;
        }
        skipOuter = false;
        // Inner loop: move towards the free-set solution, stopping at the first bound.
        bool progressed = false;
        while (res.iterations < maxIter) {
            ++res.iterations;
            if (!solveFree(G, h, x, state, z)) {
                if (justAdded >= 0) state[justAdded] = x[justAdded] >= ub ? kUpper : kLower;
                break;
            }
            double alpha = 1.0;
            int hit = -1;
            for (int i = 0; i < n; ++i) {
                if (state[i] != kFree) continue;
                if (z[i] <= 0 && x[i] - z[i] > 0) {
                    const double a = x[i] / (x[i] - z[i]);
                    if (a < alpha) alpha = a, hit = i;
                } else if (bounded && z[i] >= ub && z[i] - x[i] > 0) {
                    const double a = (ub - x[i]) / (z[i] - x[i]);
                    if (a < alpha) alpha = a, hit = i;
                }
            }
            if (hit < 0) {
                for (int i = 0; i < n; ++i)
                    if (state[i] == kFree) x[i] = z[i];
                progressed = true;
                break;
            }
            // Step to the bound and release every free variable that reached one.
            for (int i = 0; i < n; ++i)
                if (state[i] == kFree) x[i] += alpha * (z[i] - x[i]);
            if (alpha > 0) progressed = true;
            for (int i = 0; i < n; ++i) {
                if (state[i] != kFree) continue;
                if (i == hit || x[i] <= 0) {
                    if (i == hit && bounded && z[i] >= ub) x[i] = ub, state[i] = kUpper;
                    else if (x[i] <= 0 || (i == hit && z[i] <= 0)) x[i] = 0, state[i] = kLower;
                } else if (bounded && x[i] >= ub) {
                    x[i] = ub, state[i] = kUpper;
                }
            }
        }
        // A variable that left immediately (numerical tie) is not retried until x changes.
        if (progressed) justAdded = -1;
    }
    res.x = x;
    res.freeCount = static_cast<int>(std::count(state.begin(), state.end(), static_cast<char>(kFree)));
    return res;
}

NnlsResult solveNnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const NnlsOptions& o,
                     const Eigen::VectorXd& warm) {
    if (A.rows() != b.size()) throw InvalidInputError("nnls: A has " + std::to_string(A.rows()) +
                                                      " rows but b has " + std::to_string(b.size()));
    if (!A.allFinite() || !b.allFinite()) throw InvalidInputError("nnls: non-finite input");
    const Eigen::MatrixXd G = A.transpose() * A;
    const Eigen::VectorXd h = A.transpose() * b;
    return solveNnlsGram(G, h, o, warm);
}

}  // namespace wrinkle
