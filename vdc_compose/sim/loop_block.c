/* A block of control periods of the closed loop (sim/block_loop.py), in C.
 *
 * Per period, the same operations in the same order as the Python loop (sim/closed_loop.run):
 * record the state, read the sensed channels, apply the sensor model (quantised encoders,
 * backward-difference rates, pressure noise given per period, two first-order filter
 * stages), fill the controller's sensor and reference slots, call the generated step (or
 * the joint P baseline, or P-I's tip baseline, or a controller in Python, called back), record the valve
 * commands, status and outputs, advance the plant with its CasADi-generated period step,
 * and stop at a non-finite state. Compiled without contraction of multiplies and adds, so
 * every double equals the Python loop's.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

typedef int (*plant_fn)(const double **arg, double **res, long long *iw, double *w, int mem);
typedef uint32_t (*step_fn)(void *state, const void *params, const void *sensors, const void *refs, void *out);
typedef int (*python_fn)(long tick);

/* P-I's tip baseline (sim/tip_baseline.py TipProportionalController), kind 3 of the driver:
 * forward kinematics of the chain to the tip (the pivot of the passive chain, or the TCP),
 * its position Jacobian, the tip error mapped to the actuated joints by the weighted
 * pseudo-inverse J_W^+ = W^-1 J^T (J W^-1 J^T)^+ (P-I eqs. 27-29; the 3 x 3 inverse as
 * numpy.linalg.lstsq has it, by eigenvalues with those below 1e-12 of the largest cut), and
 * u = sat(k_p e_q) per valve. Geometry, weights and gains are run-time data. */
typedef struct {
    long n, nj;                 /* variant joints; model joints (1 DOF each, parents first) */
    const long *parent;         /* nj: model joint index of the parent, -1 at the base */
    const long *q_index;        /* nj: entry of the variant's q */
    const long *revolute;       /* nj: 1 revolute, 0 prismatic */
    const double *axis;         /* nj x 3, joint frame */
    const double *rotation;     /* nj x 9, placement in the parent's frame (row major) */
    const double *translation;  /* nj x 3 */
    const long *support;        /* nj: 1 when the joint moves the point */
    long point_joint;           /* model joint the point rides on */
    const double *point;        /* 3, in that joint's frame */
    long n_active; const long *active; const double *w_inv;   /* actuated joints, 1 / weight */
    const double *tcp_from_tip; /* 3 */
    long m; const double *gains; const long *joint_of;        /* valves: gain, joint */
} tip_law;

#define TIP_MAX_JOINTS 64

/* Eigen-decomposition of a symmetric 3 x 3 by cyclic Jacobi rotations: a = v diag(e) v^T. */
static void symmetric_eigen3(const double a_in[3][3], double e[3], double v[3][3]) {
    double a[3][3];
    int r, c, sweep, p, q, k;
    for (r = 0; r < 3; ++r)
        for (c = 0; c < 3; ++c) { a[r][c] = a_in[r][c]; v[r][c] = r == c ? 1.0 : 0.0; }
    for (sweep = 0; sweep < 60; ++sweep) {
        double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
        double scale = fabs(a[0][0]) + fabs(a[1][1]) + fabs(a[2][2]);
        if (off == 0.0 || off <= 1e-300 || off < 1e-18 * scale) break;
        for (p = 0; p < 2; ++p)
            for (q = p + 1; q < 3; ++q) {
                double theta, t, cs, sn, apq = a[p][q];
                if (apq == 0.0) continue;
                theta = (a[q][q] - a[p][p]) / (2.0 * apq);
                t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                cs = 1.0 / sqrt(t * t + 1.0);
                sn = t * cs;
                for (k = 0; k < 3; ++k) { /* a <- a G */
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = cs * akp - sn * akq;
                    a[k][q] = sn * akp + cs * akq;
                }
                for (k = 0; k < 3; ++k) { /* a <- G^T a */
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = cs * apk - sn * aqk;
                    a[q][k] = sn * apk + cs * aqk;
                }
                for (k = 0; k < 3; ++k) {
                    double vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = cs * vkp - sn * vkq;
                    v[k][q] = sn * vkp + cs * vkq;
                }
            }
    }
    for (k = 0; k < 3; ++k) e[k] = a[k][k];
}

/* The tip's position and its 3 x n position Jacobian (variant joint order) at q. */
static int tip_point(const tip_law *t, const double *q, double tip[3], double *jacobian) {
    double rot[TIP_MAX_JOINTS][9], pos[TIP_MAX_JOINTS][3];
    long k, r, c, i;
    if (t->nj > TIP_MAX_JOINTS) return -1;
    for (k = 0; k < t->nj; ++k) {
        const double *r0 = t->rotation + 9 * k, *t0 = t->translation + 3 * k, *ax = t->axis + 3 * k;
        const double *rp = NULL, *pp = NULL;
        double local[9], offset[3], angle = q[t->q_index[k]];
        if (t->parent[k] >= 0) { rp = rot[t->parent[k]]; pp = pos[t->parent[k]]; }
        for (r = 0; r < 3; ++r) offset[r] = t0[r];
        if (t->revolute[k]) { /* r0 Rot(axis, angle), Rodrigues */
            double s = sin(angle), co = cos(angle), kk[9], rq[9];
            kk[0] = 0; kk[1] = -ax[2]; kk[2] = ax[1];
            kk[3] = ax[2]; kk[4] = 0; kk[5] = -ax[0];
            kk[6] = -ax[1]; kk[7] = ax[0]; kk[8] = 0;
            for (r = 0; r < 3; ++r)
                for (c = 0; c < 3; ++c) {
                    double k2 = 0;
                    for (i = 0; i < 3; ++i) k2 += kk[3 * r + i] * kk[3 * i + c];
                    rq[3 * r + c] = (r == c ? 1.0 : 0.0) + s * kk[3 * r + c] + (1 - co) * k2;
                }
            for (r = 0; r < 3; ++r)
                for (c = 0; c < 3; ++c) {
                    double sum = 0;
                    for (i = 0; i < 3; ++i) sum += r0[3 * r + i] * rq[3 * i + c];
                    local[3 * r + c] = sum;
                }
        } else { /* translation along r0 axis */
            for (r = 0; r < 9; ++r) local[r] = r0[r];
            for (r = 0; r < 3; ++r) offset[r] += (r0[3 * r] * ax[0] + r0[3 * r + 1] * ax[1] + r0[3 * r + 2] * ax[2]) * angle;
        }
        for (r = 0; r < 3; ++r) {
            if (rp == NULL) {
                pos[k][r] = offset[r];
                for (c = 0; c < 3; ++c) rot[k][3 * r + c] = local[3 * r + c];
            } else {
                pos[k][r] = pp[r] + rp[3 * r] * offset[0] + rp[3 * r + 1] * offset[1] + rp[3 * r + 2] * offset[2];
                for (c = 0; c < 3; ++c)
                    rot[k][3 * r + c] = rp[3 * r] * local[c] + rp[3 * r + 1] * local[3 + c] + rp[3 * r + 2] * local[6 + c];
            }
        }
    }
    {
        const double *rj = rot[t->point_joint], *pj = pos[t->point_joint], *pl = t->point;
        for (r = 0; r < 3; ++r) tip[r] = pj[r] + rj[3 * r] * pl[0] + rj[3 * r + 1] * pl[1] + rj[3 * r + 2] * pl[2];
    }
    for (i = 0; i < 3 * t->n; ++i) jacobian[i] = 0.0;
    for (k = 0; k < t->nj; ++k) {
        const double *ax = t->axis + 3 * k;
        double w[3];
        long col = t->q_index[k];
        if (!t->support[k]) continue;
        for (r = 0; r < 3; ++r) w[r] = rot[k][3 * r] * ax[0] + rot[k][3 * r + 1] * ax[1] + rot[k][3 * r + 2] * ax[2];
        if (t->revolute[k]) { /* w x (tip - o_k) */
            double d[3];
            for (r = 0; r < 3; ++r) d[r] = tip[r] - pos[k][r];
            jacobian[0 * t->n + col] = w[1] * d[2] - w[2] * d[1];
            jacobian[1 * t->n + col] = w[2] * d[0] - w[0] * d[2];
            jacobian[2 * t->n + col] = w[0] * d[1] - w[1] * d[0];
        } else {
            for (r = 0; r < 3; ++r) jacobian[r * t->n + col] = w[r];
        }
    }
    return 0;
}

/* The point of the chain for each of `rows` joint vectors (row r at qs + r * stride): out rows x 3. */
long vdc_chain_points(const tip_law *t, const double *qs, long rows, long stride, double *out) {
    double jacobian[3 * TIP_MAX_JOINTS];
    long r;
    if (t->n > TIP_MAX_JOINTS) return -1;
    for (r = 0; r < rows; ++r)
        if (tip_point(t, qs + r * stride, out + 3 * r, jacobian) != 0) return -1;
    return 0;
}

/* The valve commands of the tip baseline at measured q for the TCP reference x_d. */
long vdc_tip_law(const tip_law *t, const double *q, const double *x_d, double *u) {
    double tip[3], jacobian[3 * TIP_MAX_JOINTS], error[3], a[3][3], e[3], v[3][3], s[3], y[3], eq[TIP_MAX_JOINTS];
    double largest = 0.0;
    long r, c, k;
    if (t->n > TIP_MAX_JOINTS || t->n_active > TIP_MAX_JOINTS) return -1;
    if (tip_point(t, q, tip, jacobian) != 0) return -1;
    for (r = 0; r < 3; ++r) error[r] = (x_d[r] - t->tcp_from_tip[r]) - tip[r];
    for (r = 0; r < 3; ++r)
        for (c = 0; c < 3; ++c) {
            double sum = 0;
            for (k = 0; k < t->n_active; ++k) {
                long j = t->active[k];
                sum += jacobian[r * t->n + j] * t->w_inv[k] * jacobian[c * t->n + j];
            }
            a[r][c] = sum;
        }
    symmetric_eigen3((const double(*)[3])a, e, v);
    for (k = 0; k < 3; ++k) if (fabs(e[k]) > largest) largest = fabs(e[k]);
    for (k = 0; k < 3; ++k) y[k] = v[0][k] * error[0] + v[1][k] * error[1] + v[2][k] * error[2];
    for (k = 0; k < 3; ++k) y[k] = (largest > 0 && fabs(e[k]) > 1e-12 * largest) ? y[k] / e[k] : 0.0;
    for (r = 0; r < 3; ++r) s[r] = v[r][0] * y[0] + v[r][1] * y[1] + v[r][2] * y[2];
    for (k = 0; k < t->n; ++k) eq[k] = 0.0;
    for (k = 0; k < t->n_active; ++k) {
        long j = t->active[k];
        eq[j] = t->w_inv[k] * (jacobian[j] * s[0] + jacobian[t->n + j] * s[1] + jacobian[2 * t->n + j] * s[2]);
    }
    for (k = 0; k < t->m; ++k) {
        double value = t->gains[k] * eq[t->joint_of[k]];
        u[k] = value < -1.0 ? -1.0 : (value > 1.0 ? 1.0 : value);
    }
    return 0;
}

typedef struct {
    /* sizes */
    long ticks, nx, n_pos, n_pres, m;
    /* sensed channels: value = (state[i] - c) - state[j], or state[i] - c when j < 0 */
    const long *pos_i, *pos_j; const double *pos_c;
    const long *rate_i, *rate_j; const double *rate_c;
    const long *pres_i, *pres_j; const double *pres_c;
    /* sensor model */
    long ideal; double period, alpha;
    const double *resolution;               /* n_pos */
    double *previous, *vel1, *vel2;         /* n_pos, updated */
    double *pres1, *pres2;                  /* n_pres, updated */
    const double *noise;                    /* ticks x n_pres */
    /* controller: kind 0 = generated step, 1 = joint P baseline, 2 = a Python callable, 3 = tip baseline */
    long kind;
    step_fn step; void *c_state; const void *c_params;
    double *c_sensors, *c_refs, *c_outputs; const uint32_t *c_status;
    const long *slot_q, *slot_dq, *slot_p;  /* n_pos, n_pos, n_pres (-1: not read) */
    long n_extra; const long *slot_extra; const double *extra;   /* ticks x n_extra */
    long n_ref; const long *slot_ref; const double *refs;        /* ticks x n_ref */
    const long *u_index;                    /* m */
    long n_rec; const long *rec_index;      /* outputs recorded every period */
    const double *gains; const long *joint_of;   /* P baseline, m */
    const tip_law *tip;                     /* kind 3: the tip baseline, x_d in refs (ticks x 3) */
    python_fn python; double *py_q, *py_dq, *py_p, *py_u; int64_t *py_status;  /* kind 2 */
    /* plant */
    plant_fn plant; const double **arg; double **res; long long *iw; double *w;
    long advance; double time;              /* start time of the next period, updated */
    double *state;                          /* nx, updated */
    /* records */
    double *rec_state, *rec_pres, *rec_u, *rec_out; int64_t *rec_status;
    long failed;                            /* tick whose step gave a non-finite state, or -1 */
} loop_block;

static double channel(const double *state, long i, long j, double c) {
    return j < 0 ? state[i] - c : (state[i] - c) - state[j];
}

long vdc_loop_block(loop_block *b) {
    const double a = b->alpha, one_minus = 1 - b->alpha;
    double q[64], dq[64], p[64], u[64];
    long k, i;
    if (b->n_pos > 64 || b->n_pres > 64 || b->m > 64) return -2;
    b->failed = -1;
    for (k = 0; k < b->ticks; ++k) {
        const double *state = b->state;
        for (i = 0; i < b->nx; ++i) b->rec_state[k * b->nx + i] = state[i];
        for (i = 0; i < b->n_pos; ++i) {
            q[i] = channel(state, b->pos_i[i], b->pos_j[i], b->pos_c[i]);
            dq[i] = channel(state, b->rate_i[i], b->rate_j[i], b->rate_c[i]);
        }
        for (i = 0; i < b->n_pres; ++i) {
            p[i] = channel(state, b->pres_i[i], b->pres_j[i], b->pres_c[i]);
            b->rec_pres[k * b->n_pres + i] = p[i];
        }
        if (!b->ideal) { /* sim/sensors.py SensorModel.measure */
            for (i = 0; i < b->n_pos; ++i) {
                double measured = rint(q[i] / b->resolution[i]) * b->resolution[i];
                double velocity = (measured - b->previous[i]) / b->period;
                b->previous[i] = measured;
                b->vel1[i] = a * b->vel1[i] + one_minus * velocity;
                b->vel2[i] = a * b->vel2[i] + one_minus * b->vel1[i];
                q[i] = measured;
                dq[i] = b->vel2[i];
            }
            for (i = 0; i < b->n_pres; ++i) {
                double noisy = p[i] + b->noise[k * b->n_pres + i];
                b->pres1[i] = a * b->pres1[i] + one_minus * noisy;
                b->pres2[i] = a * b->pres2[i] + one_minus * b->pres1[i];
                p[i] = b->pres2[i];
            }
        }
        if (b->kind == 0) {
            for (i = 0; i < b->n_pos; ++i) {
                if (b->slot_q[i] >= 0) b->c_sensors[b->slot_q[i]] = q[i];
                if (b->slot_dq[i] >= 0) b->c_sensors[b->slot_dq[i]] = dq[i];
            }
            for (i = 0; i < b->n_pres; ++i)
                if (b->slot_p[i] >= 0) b->c_sensors[b->slot_p[i]] = p[i];
            for (i = 0; i < b->n_extra; ++i) b->c_sensors[b->slot_extra[i]] = b->extra[k * b->n_extra + i];
            for (i = 0; i < b->n_ref; ++i) b->c_refs[b->slot_ref[i]] = b->refs[k * b->n_ref + i];
            b->step(b->c_state, b->c_params, b->c_sensors, b->c_refs, b->c_outputs);
            for (i = 0; i < b->m; ++i) u[i] = b->c_outputs[b->u_index[i]];
            b->rec_status[k] = (int64_t)*b->c_status;
            for (i = 0; i < b->n_rec; ++i) b->rec_out[k * b->n_rec + i] = b->c_outputs[b->rec_index[i]];
        } else if (b->kind == 2) { /* the measured signals to Python, the commands back */
            for (i = 0; i < b->n_pos; ++i) { b->py_q[i] = q[i]; b->py_dq[i] = dq[i]; }
            for (i = 0; i < b->n_pres; ++i) b->py_p[i] = p[i];
            if (b->python(k) != 0) return -4;
            for (i = 0; i < b->m; ++i) u[i] = b->py_u[i];
            b->rec_status[k] = *b->py_status;
        } else if (b->kind == 3) { /* tip_baseline.TipProportionalController */
            if (vdc_tip_law(b->tip, q, b->refs + k * b->n_ref, u) != 0) return -5;
            b->rec_status[k] = 0;
        } else { /* closed_loop.ProportionalController: u = clip(k_p (q_d - q)) */
            for (i = 0; i < b->m; ++i) {
                long j = b->joint_of[i];
                double v = b->gains[i] * (b->refs[k * b->n_ref + j] - q[j]);
                u[i] = v < -1.0 ? -1.0 : (v > 1.0 ? 1.0 : v);
            }
            b->rec_status[k] = 0;
        }
        for (i = 0; i < b->m; ++i) b->rec_u[k * b->m + i] = u[i];
        /* the plant's period: inputs state, command, period, start; output the next state */
        for (i = 0; i < b->nx; ++i) ((double *)b->arg[0])[i] = b->state[i];
        for (i = 0; i < b->m; ++i) ((double *)b->arg[1])[i] = u[i];
        ((double *)b->arg[2])[0] = b->period;
        ((double *)b->arg[3])[0] = b->time;
        if (b->plant(b->arg, b->res, b->iw, b->w, 0) != 0) return -3;
        if (b->advance) b->time = b->time + b->period;
        for (i = 0; i < b->nx; ++i) {
            b->state[i] = b->res[0][i];
        }
        for (i = 0; i < b->nx; ++i) {
            if (!isfinite(b->state[i])) {
                b->failed = k;
                return k + 1;
            }
        }
    }
    return b->ticks;
}
