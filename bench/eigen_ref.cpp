// eigen_ref.cpp - issue 4's comparison sheet solved the way ShapeOp 0.1
// solves it, restated with Eigen 3.4, so that `make bench` can measure the
// reference in the same run as kiri instead of quoting figures taken on
// another day (the machine's pace drifts by a third over minutes).
//
// This is not ShapeOp's code (its sources are not here); it is the work its
// published scheme does (Bouaziz et al., "Shape-Up", 2012; Deuss et al.,
// "ShapeOp", 2015), with the same Eigen calls:
//   initialise: every constraint's rows as triplets of one sparse A (each row
//     scaled by sqrt(weight * rest measure)), A^T, N = A^T A, and
//     SimplicialLDLT (AMD ordering) analyse + factorize of N;
//   each iteration: all projections in one OpenMP loop into a 3 x rows
//     matrix P, then x = N^-1 (A^T P^T), one solve per coordinate, the
//     three coordinates in an OpenMP loop (which is how two threads make
//     ShapeOp's global step faster: 16 ms a solve at N=316, 27-30 ms an
//     iteration on two threads against 48-53 on one).
// Its energies after 1, 10 and 100 iterations are printed so that the bench
// can check it solves the same problem as `kiri bench`.
//
// usage: eigen_ref N bending(0|1) iterations threads(0: all cores)
// prints `key: value` lines (seconds, milliseconds per iteration, MB).
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <omp.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

typedef Eigen::SparseMatrix<double> Sparse;
typedef Eigen::Triplet<double> Triplet;

namespace {

struct Edge {
    int i, j;
    double rest, sw; // sw = sqrt(weight * rest length)
};
struct Close {
    int i;
    double sw, t[3]; // sw = sqrt(weight)
};
struct Bend {
    int v[4];
    double cw[4], h0, sc, s; // cotangent weights, rest |H|, sqrt(3/(A0+A1)), sqrt(weight) * sc
};

double now()
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

// The sheet of issue 4 (the same vertex and constraint order as kiri's bench.c).
struct Sheet {
    int N;
    std::vector<double> x; // 3 per vertex
    std::vector<Edge> edges;
    std::vector<Close> close;
    std::vector<Bend> bends;

    const double *p(int v) const { return &x[3 * (size_t)v]; }

    void edge(int a, int b)
    {
        double d[3], l2 = 0;
        for (int k = 0; k < 3; k++)
            d[k] = p(b)[k] - p(a)[k], l2 += d[k] * d[k];
        double rest = std::sqrt(l2);
        edges.push_back({a, b, rest, std::sqrt(rest)}); // weight 1
    }

    // cotangent weights of the mean-curvature vector across edge (v0, v1),
    // opposite vertices v2 and v3
    void bend(int v0, int v1, int v2, int v3)
    {
        const double *q[4] = {p(v0), p(v1), p(v2), p(v3)};
        auto sub = [](const double *a, const double *b, double *o) {
            for (int k = 0; k < 3; k++)
                o[k] = a[k] - b[k];
        };
        auto dot = [](const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
        auto area = [](const double *a, const double *b) {
            double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
            return 0.5 * std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        };
        double e01[3], e02[3], e03[3], e10[3], e12[3], e13[3];
        sub(q[1], q[0], e01), sub(q[2], q[0], e02), sub(q[3], q[0], e03);
        sub(q[0], q[1], e10), sub(q[2], q[1], e12), sub(q[3], q[1], e13);
        double a0 = area(e01, e02), a1 = area(e01, e03);
        double c0t0 = dot(e01, e02) / (2 * a0), c1t0 = dot(e10, e12) / (2 * a0);
        double c0t1 = dot(e01, e03) / (2 * a1), c1t1 = dot(e10, e13) / (2 * a1);
        Bend b = {{v0, v1, v2, v3}, {c1t0 + c1t1, c0t0 + c0t1, -(c0t0 + c1t0), -(c0t1 + c1t1)}, 0, 0, 0};
        double h[3] = {0, 0, 0};
        for (int a = 0; a < 4; a++)
            for (int k = 0; k < 3; k++)
                h[k] += b.cw[a] * q[a][k];
        b.h0 = std::sqrt(dot(h, h));
        b.sc = std::sqrt(3 / (a0 + a1));
        b.s = b.sc; // weight 1
        bends.push_back(b);
    }

    Sheet(int n, bool bending) : N(n), x(3 * (size_t)n * n)
    {
        auto V = [n](int i, int j) { return j * n + i; };
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                double *q = &x[3 * (size_t)V(i, j)];
                q[0] = i, q[1] = j, q[2] = 1e-3 * std::sin((double)i) * std::cos((double)j);
            }
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                if (i + 1 < N)
                    edge(V(i, j), V(i + 1, j));
                if (j + 1 < N)
                    edge(V(i, j), V(i, j + 1));
                if (i + 1 < N && j + 1 < N)
                    edge(V(i, j), V(i + 1, j + 1));
            }
        for (int i = 0; i < N; i++) {
            const double *q = p(V(i, N - 1));
            close.push_back({V(i, N - 1), std::sqrt(1e3), {q[0], q[1], q[2]}});
        }
        const double *c = p(V(N - 1, 0));
        close.push_back({V(N - 1, 0), std::sqrt(1e2), {c[0] + 0.3 * N, c[1] - 0.1 * N, c[2] + 0.2 * N}});
        if (bending)
            for (int j = 0; j < N; j++)
                for (int i = 0; i < N; i++) {
                    if (i + 1 < N && j > 0 && j + 1 < N)
                        bend(V(i, j), V(i + 1, j), V(i + 1, j + 1), V(i, j - 1));
                    if (j + 1 < N && i > 0 && i + 1 < N)
                        bend(V(i, j), V(i, j + 1), V(i + 1, j + 1), V(i - 1, j));
                    if (i + 1 < N && j + 1 < N)
                        bend(V(i, j), V(i + 1, j + 1), V(i + 1, j), V(i, j + 1));
                }
    }

    int rows() const { return (int)(edges.size() + close.size() + bends.size()); }

    void triplets(std::vector<Triplet> &t) const
    {
        int r = 0;
        for (const Edge &e : edges) {
            t.push_back(Triplet(r, e.i, -e.sw / e.rest));
            t.push_back(Triplet(r, e.j, e.sw / e.rest));
            r++;
        }
        for (const Close &c : close)
            t.push_back(Triplet(r++, c.i, c.sw));
        for (const Bend &b : bends) {
            for (int k = 0; k < 4; k++)
                t.push_back(Triplet(r, b.v[k], b.s * b.cw[k]));
            r++;
        }
    }

    // Every projection, into column r of P (3 x rows); returns the energy
    // sum |A_r x - P_r|^2 at x.
    double project(const Eigen::Matrix3Xd &X, Eigen::Matrix3Xd &P) const
    {
        double energy = 0;
        const int ne = (int)edges.size(), nc = (int)close.size(), nb = (int)bends.size();
#pragma omp parallel reduction(+ : energy)
        {
#pragma omp for nowait
            for (int c = 0; c < ne; c++) {
                const Edge &e = edges[c];
                Eigen::Vector3d d = (X.col(e.j) - X.col(e.i)) / e.rest;
                double l = d.norm(), cl = clampd(l, 1, 1); /* the sheet's range: [1, 1] */
                Eigen::Vector3d pr = l > 0 ? Eigen::Vector3d(d * (cl / l)) : Eigen::Vector3d(cl, 0, 0);
                P.col(c) = e.sw * pr;
                energy += e.sw * e.sw * (d - pr).squaredNorm();
            }
#pragma omp for nowait
            for (int c = 0; c < nc; c++) {
                const Close &q = close[c];
                Eigen::Vector3d t(q.t[0], q.t[1], q.t[2]);
                P.col(ne + c) = q.sw * t;
                energy += q.sw * q.sw * (X.col(q.i) - t).squaredNorm();
            }
#pragma omp for nowait
            for (int c = 0; c < nb; c++) {
                const Bend &b = bends[c];
                Eigen::Vector3d h = Eigen::Vector3d::Zero();
                for (int k = 0; k < 4; k++)
                    h += b.cw[k] * X.col(b.v[k]);
                Eigen::Vector3d pr = Eigen::Vector3d::Zero();
                double l = h.norm();
                // flat at rest: driven flat (ShapeOp's rule); else the
                // sheet's range [1, 1] times the rest value
                if (!(b.h0 <= 1e-6 * std::sqrt(3.0) / b.sc) && l > 0)
                    pr = h * (clampd(l, b.h0, b.h0) / l);
                P.col(ne + nc + c) = b.s * pr;
                energy += b.s * b.s * (h - pr).squaredNorm();
            }
        }
        return energy;
    }
};

double peak_rss_mb()
{
    struct rusage ru;
    return getrusage(RUSAGE_SELF, &ru) ? NAN : (double)ru.ru_maxrss / 1024.0;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc != 5) {
        std::fprintf(stderr, "usage: %s N bending(0|1) iterations threads\n", argv[0]);
        return 2;
    }
    int N = std::atoi(argv[1]), bending = std::atoi(argv[2]), iters = std::atoi(argv[3]);
    int threads = std::atoi(argv[4]);
    if (N < 2 || N > 20000 || iters < 0) {
        std::fprintf(stderr, "eigen_ref: N must be in 2..20000 and iterations >= 0\n");
        return 2;
    }
    if (threads > 0)
        omp_set_num_threads(threads);
    Sheet sh(N, bending != 0);
    const int n = N * N, rows = sh.rows();

    double t0 = now();
    std::vector<Triplet> trip;
    sh.triplets(trip);
    Sparse A(rows, n);
    A.setFromTriplets(trip.begin(), trip.end());
    Sparse At = A.transpose();
    Sparse Nm = At * A;
    double t1 = now();
    Eigen::SimplicialLDLT<Sparse> ldlt;
    ldlt.analyzePattern(Nm);
    double t2 = now();
    ldlt.factorize(Nm);
    double t3 = now();
    if (ldlt.info() != Eigen::Success) {
        std::fprintf(stderr, "eigen_ref: factorization failed\n");
        return 1;
    }
    std::vector<Triplet>().swap(trip);

    Eigen::Matrix3Xd X(3, n), P(3, rows);
    for (int v = 0; v < n; v++)
        X.col(v) = Eigen::Vector3d(sh.p(v)[0], sh.p(v)[1], sh.p(v)[2]);
    double t_local = 0, t_global = 0, e[3] = {NAN, NAN, NAN};
    const int marks[3] = {1, 10, 100};
    for (int it = 1; it <= iters; it++) {
        double a = now();
        sh.project(X, P);
        double b = now();
        // one solve per coordinate, the three shared among the threads
#pragma omp parallel for
        for (int k = 0; k < 3; k++) {
            Eigen::VectorXd rhs = At * P.row(k).transpose();
            X.row(k) = ldlt.solve(rhs).transpose();
        }
        double c = now();
        t_local += b - a, t_global += c - b;
        for (int k = 0; k < 3; k++)
            if (it == marks[k]) // the energy at x_k, outside the timed step
                e[k] = sh.project(X, P);
    }
    std::printf("vertices: %d\nrows: %d\n", n, rows);
    std::printf("threads: %d\n", threads > 0 ? threads : omp_get_max_threads());
    std::printf("init_s: %.6f\nassemble_s: %.6f\nanalyse_s: %.6f\nfactorize_s: %.6f\n", t3 - t0, t1 - t0,
                t2 - t1, t3 - t2);
    std::printf("nnz_factor: %ld\n", (long)ldlt.matrixL().nestedExpression().nonZeros() + n);
    if (iters > 0)
        std::printf("ms_per_iter: %.4f\nlocal_ms: %.4f\nglobal_ms: %.4f\n", 1e3 * (t_local + t_global) / iters,
                    1e3 * t_local / iters, 1e3 * t_global / iters);
    for (int k = 0; k < 3; k++)
        if (iters >= marks[k])
            std::printf("energy_%d: %.10g\n", marks[k], e[k]);
    std::printf("peak_rss_mb: %.1f\n", peak_rss_mb());
    return 0;
}
