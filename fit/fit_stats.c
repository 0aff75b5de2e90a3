/* fit_stats.c: standard errors and identifiability at the optimum. The covariance of the
 * (log) parameters is s2 (J'J)^-1; it is computed from the column-scaled normal matrix
 * R = D^-1 J'J D^-1 (D the column norms) by its eigen-decomposition, so that a column that is
 * (nearly) a combination of others shows as a (nearly) zero eigenvalue instead of a huge,
 * confident-looking number. A parameter is determined when its column is not negligible, it
 * takes no part in a null direction of R, and its relative standard error is below 30 %. */
#include <math.h>
#include <string.h>

#include "fit.h"

#define N LUGRI_FIT_MAXP

/* Eigen-decomposition of the symmetric n x n matrix a (destroyed) by cyclic Jacobi
 * rotations: a's diagonal receives the eigenvalues, v the eigenvectors as columns. */
static void s_jacobi(int n, double a[N][N], double v[N][N])
{
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            v[i][j] = i == j;
    for (int sweep = 0; sweep < 100; sweep++) {
        double off = 0;
        for (int i = 0; i < n; i++)
            for (int j = i + 1; j < n; j++)
                off += a[i][j] * a[i][j];
        if (off < 1e-30)
            return;
        for (int p = 0; p < n; p++)
            for (int q = p + 1; q < n; q++) {
                if (fabs(a[p][q]) < 1e-300)
                    continue;
                double th = (a[q][q] - a[p][p]) / (2 * a[p][q]);
                double t = (th >= 0 ? 1 : -1) / (fabs(th) + sqrt(th * th + 1));
                double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < n; k++) {
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < n; k++) {
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < n; k++) {
                    double vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = c * vkp - s * vkq;
                    v[k][q] = s * vkp + c * vkq;
                }
            }
    }
}

void lugri_fit_stats(const double *J, size_t m, int np, double s2, double se[N], double corr[N][N],
                     int determined[N], int partner[N])
{
    double d[N], A[N][N], V[N][N];
    double dmax = 0;
    for (int j = 0; j < np; j++) {
        double acc = 0;
        for (size_t i = 0; i < m; i++)
            acc += J[(size_t)j * m + i] * J[(size_t)j * m + i];
        d[j] = sqrt(acc);
        dmax = fmax(dmax, d[j]);
    }
    int dead[N] = {0};
    for (int j = 0; j < np; j++)
        dead[j] = !(d[j] > 1e-9 * dmax) || !(d[j] > 0);
    for (int i = 0; i < np; i++)
        for (int j = 0; j < np; j++) {
            double acc = 0;
            if (!dead[i] && !dead[j])
                for (size_t r = 0; r < m; r++)
                    acc += J[(size_t)i * m + r] * J[(size_t)j * m + r];
            A[i][j] = dead[i] || dead[j] ? (i == j) : acc / (d[i] * d[j]);
        }
    s_jacobi(np, A, V);
    double lmax = 0;
    for (int k = 0; k < np; k++)
        lmax = fmax(lmax, A[k][k]);
    /* the pseudo-inverse of R, dropping directions below 1e-12 of the largest */
    double Ri[N][N];
    memset(Ri, 0, sizeof Ri);
    int null_part[N] = {0};
    for (int k = 0; k < np; k++) {
        double l = A[k][k];
        if (l > 1e-12 * lmax) {
            for (int i = 0; i < np; i++)
                for (int j = 0; j < np; j++)
                    Ri[i][j] += V[i][k] * V[j][k] / l;
        } else {
            for (int i = 0; i < np; i++)
                null_part[i] |= fabs(V[i][k]) > 0.1;
        }
    }
    for (int i = 0; i < np; i++) {
        se[i] = dead[i] ? INFINITY : sqrt(fmax(s2, 0) * Ri[i][i]) / d[i];
        if (null_part[i])
            se[i] = INFINITY;
    }
    for (int i = 0; i < np; i++)
        for (int j = 0; j < np; j++) {
            double den = sqrt(Ri[i][i] * Ri[j][j]);
            corr[i][j] = i == j ? 1.0 : (den > 0 && !dead[i] && !dead[j] ? Ri[i][j] / den : 0.0);
        }
    /* collinear columns: where the inverse fails, the columns' own correlation tells */
    for (int i = 0; i < np; i++) {
        partner[i] = -1;
        double best = 0;
        for (int j = 0; j < np; j++) {
            if (j == i)
                continue;
            double c = fabs(corr[i][j]);
            if (null_part[i] && null_part[j])
                c = 1.0 + c; /* both in the same null direction: the partner first */
            if (c > best) {
                best = c;
                partner[i] = j;
            }
        }
        determined[i] = !dead[i] && !null_part[i] && se[i] < 0.3;
    }
}
