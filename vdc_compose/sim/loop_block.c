/* A block of control periods of the closed loop (sim/block_loop.py), in C.
 *
 * Per period, the same operations in the same order as the Python loop (sim/closed_loop.run):
 * record the state, read the sensed channels, apply the sensor model (quantised encoders,
 * backward-difference rates, pressure noise given per period, two first-order filter
 * stages), fill the controller's sensor and reference slots, call the generated step (or
 * the joint P baseline, or a controller in Python, called back), record the valve
 * commands, status and outputs, advance the plant with its CasADi-generated period step,
 * and stop at a non-finite state. Compiled without contraction of multiplies and adds, so
 * every double equals the Python loop's.
 */
#include <math.h>
#include <stdint.h>

typedef int (*plant_fn)(const double **arg, double **res, long long *iw, double *w, int mem);
typedef uint32_t (*step_fn)(void *state, const void *params, const void *sensors, const void *refs, void *out);
typedef int (*python_fn)(long tick);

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
    /* controller: kind 0 = generated step, 1 = joint P baseline, 2 = a Python callable */
    long kind;
    step_fn step; void *c_state; const void *c_params;
    double *c_sensors, *c_refs, *c_outputs; const uint32_t *c_status;
    const long *slot_q, *slot_dq, *slot_p;  /* n_pos, n_pos, n_pres (-1: not read) */
    long n_extra; const long *slot_extra; const double *extra;   /* ticks x n_extra */
    long n_ref; const long *slot_ref; const double *refs;        /* ticks x n_ref */
    const long *u_index;                    /* m */
    long n_rec; const long *rec_index;      /* outputs recorded every period */
    const double *gains; const long *joint_of;   /* P baseline, m */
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
