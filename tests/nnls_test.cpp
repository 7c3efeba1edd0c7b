// Lawson-Hanson NNLS (and its bounded variant) against brute-force enumeration of
// active sets on random small problems.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "wrinkle/error.hpp"
#include "wrinkle/track/nnls.hpp"

using namespace wrinkle;

namespace {

// Exact solution of min ||Ax-b||^2, 0 <= x <= ub, by enumerating every assignment of
// each variable to {lower, free, upper} (upper only when ub is finite): solve the
// free subproblem, keep feasible candidates, return the one with the least objective.
Eigen::VectorXd bruteForce(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double ub) {
    const int n = static_cast<int>(A.cols());
    const int states = std::isfinite(ub) ? 3 : 2;
    int total = 1;
    for (int i = 0; i < n; ++i) total *= states;
    double bestF = 1e300;
    Eigen::VectorXd best = Eigen::VectorXd::Zero(n);
    for (int code = 0; code < total; ++code) {
        std::vector<int> st(n);
        int c = code;
        for (int i = 0; i < n; ++i) st[i] = c % states, c /= states;
        Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
        std::vector<int> F;
        for (int i = 0; i < n; ++i) {
            if (st[i] == 1) F.push_back(i);
            if (st[i] == 2) x[i] = ub;
        }
        if (!F.empty()) {
            Eigen::MatrixXd Af(A.rows(), F.size());
            for (size_t j = 0; j < F.size(); ++j) Af.col(j) = A.col(F[j]);
            const Eigen::VectorXd r = b - A * x;
            const Eigen::VectorXd xf = Af.colPivHouseholderQr().solve(r);
            bool feasible = true;
            for (size_t j = 0; j < F.size(); ++j) {
                if (xf[j] < 0 || xf[j] > ub) feasible = false;
                x[F[j]] = xf[j];
            }
            if (!feasible) continue;
        }
        const double f = (A * x - b).squaredNorm();
        if (f < bestF) bestF = f, best = x;
    }
    return best;
}

struct Problem {
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
};

Problem randomProblem(std::mt19937& rng, int m, int n) {
    std::normal_distribution<double> g;
    Problem p;
    p.A.resize(m, n);
    for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) p.A(i, j) = g(rng);
    // A target from a mix of interior, negative and > 1 weights so that all three states occur.
    Eigen::VectorXd xt(n);
    for (int j = 0; j < n; ++j) xt[j] = 1.6 * g(rng) * 0.7 + 0.3;
    p.b = p.A * xt;
    for (int i = 0; i < m; ++i) p.b[i] += 0.3 * g(rng);
    return p;
}

}  // namespace

TEST(Nnls, MatchesBruteForceOnRandomProblems) {
    std::mt19937 rng(42);
    int maxFree = 0, minFree = 100;
    for (int trial = 0; trial < 300; ++trial) {
        const int n = 2 + trial % 6, m = n + 2 + trial % 5;
        const Problem p = randomProblem(rng, m, n);
        const auto r = solveNnls(p.A, p.b);
        ASSERT_TRUE(r.converged) << r.report();
        const Eigen::VectorXd x = bruteForce(p.A, p.b, std::numeric_limits<double>::infinity());
        ASSERT_LT((r.x - x).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial << "\n" << r.x.transpose() << "\n"
                                                         << x.transpose();
        maxFree = std::max(maxFree, r.freeCount);
        minFree = std::min(minFree, r.freeCount);
    }
    EXPECT_LT(minFree, maxFree);  // the problems exercised different active sets
}

TEST(Nnls, BoundedMatchesBruteForce) {
    std::mt19937 rng(7);
    int upperHits = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const int n = 2 + trial % 5, m = n + 3;
        const Problem p = randomProblem(rng, m, n);
        NnlsOptions o;
        o.upperBound = 1.0;
        const auto r = solveNnls(p.A, p.b, o);
        ASSERT_TRUE(r.converged) << r.report();
        const Eigen::VectorXd x = bruteForce(p.A, p.b, 1.0);
        ASSERT_LT((r.x - x).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial << "\n" << r.x.transpose() << "\n"
                                                         << x.transpose();
        upperHits += static_cast<int>((r.x.array() == 1.0).count());
    }
    EXPECT_GT(upperHits, 50);
}

TEST(Nnls, WarmStartGivesSameAnswerInFewerSolves) {
    std::mt19937 rng(3);
    int coldSolves = 0, warmSolves = 0;
    for (int trial = 0; trial < 100; ++trial) {
        const int n = 20, m = 60;
        Problem p = randomProblem(rng, m, n);
        NnlsOptions o;
        o.upperBound = 1.0;
        const auto first = solveNnls(p.A, p.b, o);
        // The next "frame": a slightly different right-hand side.
        std::normal_distribution<double> g;
        for (int i = 0; i < m; ++i) p.b[i] += 0.01 * g(rng);
        const auto cold = solveNnls(p.A, p.b, o);
        const auto warm = solveNnls(p.A, p.b, o, first.x);
        ASSERT_TRUE(cold.converged && warm.converged);
        ASSERT_LT((cold.x - warm.x).cwiseAbs().maxCoeff(), 1e-9);
        coldSolves += cold.iterations;
        warmSolves += warm.iterations;
    }
    std::printf("solves: cold %d, warm %d\n", coldSolves, warmSolves);
    EXPECT_LT(warmSolves * 3, coldSolves);
}

TEST(Nnls, RejectsBadInput) {
    EXPECT_THROW(solveNnls(Eigen::MatrixXd::Ones(3, 2), Eigen::VectorXd::Ones(4)), InvalidInputError);
    Eigen::MatrixXd A = Eigen::MatrixXd::Ones(3, 2);
    A(0, 0) = std::nan("");
    EXPECT_THROW(solveNnls(A, Eigen::VectorXd::Ones(3)), InvalidInputError);
    NnlsOptions o;
    o.upperBound = -1;
    EXPECT_THROW(solveNnls(Eigen::MatrixXd::Ones(3, 2), Eigen::VectorXd::Ones(3), o), InvalidInputError);
    // A rank-deficient problem still returns a feasible minimizer.
    Eigen::MatrixXd D(3, 2);
    D << 1, 1, 2, 2, 3, 3;
    const auto r = solveNnls(D, Eigen::Vector3d(1, 2, 3));
    EXPECT_NEAR((D * r.x - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-9);
    EXPECT_GE(r.x.minCoeff(), 0.0);
}

TEST(Nnls, KktHoldsAtTheTrackersSize) {
    // 57 shapes, as the tracker's ICT rigs: too many for brute force, so the optimality
    // conditions: w = h - G x is ~0 on free weights, <= 0 at 0 and >= 0 at the upper bound.
    std::mt19937 rng(57);
    for (int trial = 0; trial < 10; ++trial) {
        const int n = 57, m = 200;
        const Problem p = randomProblem(rng, m, n);
        NnlsOptions o;
        o.upperBound = 1.0;
        const auto r = solveNnls(p.A, p.b, o);
        ASSERT_TRUE(r.converged) << r.report();
        const Eigen::MatrixXd G = p.A.transpose() * p.A;
        const Eigen::VectorXd w = p.A.transpose() * p.b - G * r.x;
        const double tol = 1e-8 * G.diagonal().maxCoeff();
        int free = 0;
        for (int i = 0; i < n; ++i) {
            ASSERT_GE(r.x[i], 0.0);
            ASSERT_LE(r.x[i], 1.0);
            if (r.x[i] == 0.0) EXPECT_LE(w[i], tol) << i;
            else if (r.x[i] == 1.0) EXPECT_GE(w[i], -tol) << i;
            else {
                EXPECT_NEAR(w[i], 0.0, tol) << i;
                ++free;
            }
        }
        EXPECT_GT(free, 10);
    }
}

TEST(Nnls, SingularFreeSetIsStillSolved) {
    // A duplicated column: a free set holding both is singular in exact arithmetic (the
    // Cholesky meets a zero or rounding-sized pivot; a non-positive one sends it to the
    // pivoting LDLT). The objective is brute force's (the split between the twins is not unique).
    std::mt19937 rng(11);
    for (int trial = 0; trial < 50; ++trial) {
        const int n = 4, m = 9;
        Problem p = randomProblem(rng, m, n);
        p.A.col(3) = p.A.col(1);
        const auto r = solveNnls(p.A, p.b);
        const Eigen::VectorXd x = bruteForce(p.A, p.b, std::numeric_limits<double>::infinity());
        ASSERT_TRUE(r.x.allFinite());
        EXPECT_NEAR((p.A * r.x - p.b).squaredNorm(), (p.A * x - p.b).squaredNorm(), 1e-8) << "trial " << trial;
    }
}
