/* Integration of one FMI 2.0 / 3.0 model-exchange instance over communication steps, with its
 * events, through the FMU's own function pointers (fmpy loaded the library).
 *
 * The same algorithm as the Python fallback in cosim/blocks/fmu_me.py (MEIntegrator), operation
 * for operation, so the two agree to the last bit: RK4 sub-steps; after every accepted step,
 * state events (an event indicator changing sign, located by safeguarded secant/bisection on the
 * re-integrated step), time events (the FMU's next event time hit exactly) and step events
 * (completedIntegratorStep asking for event mode); each event runs the FMI event iteration. An
 * FMU that requests termination stops the integration where it asked (terminated, t). Input and
 * parameter events (me_input_event) set discrete Real inputs in event mode.
 *
 * Used by MEIntegrator.advance (one call per communication step) and by the compiled FMU loop
 * (cosim/blocks/fmu_loop.py), which includes this file. The layout of me_t is mirrored by
 * fmu_me.MEState (ctypes). */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <string.h>

enum { ME_SET_TIME, ME_SET_X, ME_GET_X, ME_GET_DX, ME_GET_Z, ME_ENTER_EVENT, ME_ENTER_CONT, ME_UPDATE,
       ME_COMPLETED, ME_SET_REAL, ME_NFN };
enum { EV_NONE, EV_TIME, EV_STATE, EV_STEP, EV_INPUT, EV_PARAMETER };

typedef struct {
    void *c;
    void *fn[ME_NFN];
    int version, nx, nz, call_completed, substeps, no_set_prior;
    int terminated, next_defined, n_events, max_events, fail_fn, fail_status;
    double max_step, event_tol, t, next_event, t_inst;
    double *x, *z, *work; /* work: 9 nx + 4 nz doubles */
    double *event_t;
    int *event_kind;
} me_t;

typedef struct { int needed, terminate, nominals, values, next_defined; double next; } me_fmi2_event_info;
typedef int (*me_time_t)(void *, double);
typedef int (*me_vec_t)(void *, double *, size_t);
typedef int (*me_void_t)(void *);
typedef int (*me_update2_t)(void *, me_fmi2_event_info *);
typedef int (*me_update3_t)(void *, bool *, bool *, bool *, bool *, bool *, double *);
typedef int (*me_completed2_t)(void *, int, int *, int *);
typedef int (*me_completed3_t)(void *, bool, bool *, bool *);
typedef int (*me_set_real2_t)(void *, const unsigned *, size_t, const double *);
typedef int (*me_set_f64_t)(void *, const unsigned *, size_t, const double *, size_t);

#define ME_TRY(fn_, call_) do { int s_ = (call_); if (s_ > 1) { m->fail_fn = (fn_); m->fail_status = s_; return 1; } } while (0)
#define ME_VEC(m_, i_, v_) (((me_vec_t)(m_)->fn[i_])((m_)->c, (v_), (size_t)(m_)->nx))

static int me_set_time(me_t *m, double t) {
    m->t_inst = t;
    return ((me_time_t)m->fn[ME_SET_TIME])(m->c, t);
}

static int me_get_z(me_t *m, double *z) { return ((me_vec_t)m->fn[ME_GET_Z])(m->c, z, (size_t)m->nz); }

/* x1 = RK4 step of the FMU's derivatives from (t, x0) over h */
static int me_rk4(me_t *m, double t, double h, const double *x0, double *x1) {
    int nx = m->nx, j;
    double *k1 = m->work, *k2 = k1 + nx, *k3 = k2 + nx, *k4 = k3 + nx, *xt = k4 + nx;
    ME_TRY(ME_SET_TIME, me_set_time(m, t));
    ME_TRY(ME_SET_X, ME_VEC(m, ME_SET_X, (double *)x0));
    ME_TRY(ME_GET_DX, ME_VEC(m, ME_GET_DX, k1));
    for (j = 0; j < nx; j++) xt[j] = x0[j] + h / 2 * k1[j];
    ME_TRY(ME_SET_TIME, me_set_time(m, t + h / 2));
    ME_TRY(ME_SET_X, ME_VEC(m, ME_SET_X, xt));
    ME_TRY(ME_GET_DX, ME_VEC(m, ME_GET_DX, k2));
    for (j = 0; j < nx; j++) xt[j] = x0[j] + h / 2 * k2[j];
    ME_TRY(ME_SET_X, ME_VEC(m, ME_SET_X, xt));
    ME_TRY(ME_GET_DX, ME_VEC(m, ME_GET_DX, k3));
    for (j = 0; j < nx; j++) xt[j] = x0[j] + h * k3[j];
    ME_TRY(ME_SET_TIME, me_set_time(m, t + h));
    ME_TRY(ME_SET_X, ME_VEC(m, ME_SET_X, xt));
    ME_TRY(ME_GET_DX, ME_VEC(m, ME_GET_DX, k4));
    for (j = 0; j < nx; j++) x1[j] = x0[j] + h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    return 0;
}

static int me_indicators(me_t *m, double t, const double *x, double *z) {
    ME_TRY(ME_SET_TIME, me_set_time(m, t));
    ME_TRY(ME_SET_X, ME_VEC(m, ME_SET_X, (double *)x));
    ME_TRY(ME_GET_Z, me_get_z(m, z));
    return 0;
}

/* indicators that changed sign from za to zb (reaching zero counts) */
static int me_crossed(int i, const double *za, const double *zb) {
    return (za[i] > 0 && zb[i] <= 0) || (za[i] < 0 && zb[i] >= 0);
}

static int me_any_crossed(int nz, const double *za, const double *zb) {
    for (int i = 0; i < nz; i++)
        if (me_crossed(i, za, zb)) return 1;
    return 0;
}

static void me_log_event(me_t *m, double t, int kind) {
    if (m->n_events < m->max_events) {
        m->event_t[m->n_events] = t;
        m->event_kind[m->n_events] = kind;
    }
    m->n_events++;
}

/* one FMI event iteration in event mode, then back to continuous-time mode */
static int me_event_iteration(me_t *m, int first) {
    int changed = 0, again, term, values, defined;
    double next;
    for (;;) {
        int s;
        if (m->version == 2) {
            me_fmi2_event_info e = {0, 0, 0, 0, 0, 0.0};
            s = ((me_update2_t)m->fn[ME_UPDATE])(m->c, &e);
            again = e.needed; term = e.terminate; values = e.values; defined = e.next_defined; next = e.next;
        } else {
            bool a = false, b = false, nominals = false, v = false, d = false;
            next = 0.0;
            s = ((me_update3_t)m->fn[ME_UPDATE])(m->c, &a, &b, &nominals, &v, &d, &next);
            again = a; term = b; values = v; defined = d;
        }
        ME_TRY(ME_UPDATE, s);
        changed |= values;
        if (term) {
            m->terminated = 1;
            return 0;
        }
        if (!again) break;
    }
    m->next_defined = defined;
    m->next_event = next;
    ME_TRY(ME_ENTER_CONT, ((me_void_t)m->fn[ME_ENTER_CONT])(m->c));
    if (changed || first) ME_TRY(ME_GET_X, ME_VEC(m, ME_GET_X, m->x));
    if (m->nz) ME_TRY(ME_GET_Z, me_get_z(m, m->z));
    return 0;
}

/* accept (t, x): completed integrator step, then the event iteration if an event is due */
static int me_commit(me_t *m, double t, const double *x, int kind) {
    m->t = t;
    if (x != m->x) memcpy(m->x, x, sizeof(double) * (size_t)m->nx);
    ME_TRY(ME_SET_TIME, me_set_time(m, t));
    ME_TRY(ME_SET_X, ME_VEC(m, ME_SET_X, m->x));
    for (int j = 0; j < m->nx; j++)
        if (!isfinite(m->x[j])) return 0; /* no events from a diverged state: the master stops on this row */
    if (m->call_completed) {
        int s, enter, term;
        if (m->version == 2) {
            enter = term = 0;
            s = ((me_completed2_t)m->fn[ME_COMPLETED])(m->c, m->no_set_prior, &enter, &term);
        } else {
            bool e = false, tt = false;
            s = ((me_completed3_t)m->fn[ME_COMPLETED])(m->c, m->no_set_prior != 0, &e, &tt);
            enter = e; term = tt;
        }
        ME_TRY(ME_COMPLETED, s);
        if (term) {
            m->terminated = 1;
            return 0;
        }
        if (enter && kind == EV_NONE) kind = EV_STEP;
    }
    if (kind != EV_NONE) {
        me_log_event(m, t, kind);
        ME_TRY(ME_ENTER_EVENT, ((me_void_t)m->fn[ME_ENTER_EVENT])(m->c));
        return me_event_iteration(m, 0);
    }
    if (m->nz) ME_TRY(ME_GET_Z, me_get_z(m, m->z));
    return 0;
}

/* earliest indicator crossing in (t0, tb]: the right end of a bracket shorter than the tolerance
 * (secant estimates, bisection when one end stalls); xb, zb hold the right end on entry and exit */
static int me_locate(me_t *m, double t0, const double *x0, double *za, double *tb, double *xb, double *zb) {
    int nx = m->nx, nz = m->nz;
    double *xm = m->work + 8 * nx, *zm = m->work + 9 * nx + 3 * nz;
    double ta = t0, tol = m->event_tol * fmax(1.0, fabs(*tb));
    char older = 0, newer = 0;
    while (*tb - ta > tol) {
        double frac = INFINITY;
        int first = 1;
        for (int i = 0; i < nz; i++) {
            if (!me_crossed(i, za, zb)) continue;
            double f = za[i] != zb[i] ? za[i] / (za[i] - zb[i]) : 0.5;
            if (first || f < frac) frac = f;
            first = 0;
        }
        if ((older == newer && newer != 0) || !(0.0 < frac && frac < 1.0)) frac = 0.5;
        double tm = ta + frac * (*tb - ta), lo = ta + tol / 4, hi = *tb - tol / 4;
        if (lo > tm) tm = lo;
        if (hi < tm) tm = hi;
        if (me_rk4(m, t0, tm - t0, x0, xm) || me_indicators(m, tm, xm, zm)) return 1;
        older = newer;
        if (me_any_crossed(nz, za, zm)) {
            *tb = tm;
            memcpy(xb, xm, sizeof(double) * (size_t)nx);
            memcpy(zb, zm, sizeof(double) * (size_t)nz);
            newer = 'b';
        } else {
            ta = tm;
            memcpy(za, zm, sizeof(double) * (size_t)nz);
            newer = 'a';
        }
    }
    return 0;
}

/* one RK4 step from (m->t, m->x) to stop, cut at the first state event: (*t_new, x_new, *event) */
static int me_rk4_step(me_t *m, double stop, double *t_new, double *x_new, int *event) {
    int nx = m->nx, nz = m->nz;
    double *x0 = m->work + 5 * nx, *z1 = m->work + 9 * nx, *za = z1 + nz;
    double t0 = m->t;
    memcpy(x0, m->x, sizeof(double) * (size_t)nx);
    *t_new = stop;
    *event = 0;
    if (me_rk4(m, t0, stop - t0, x0, x_new)) return 1;
    if (nz == 0) return 0;
    if (me_indicators(m, stop, x_new, z1)) return 1;
    if (!me_any_crossed(nz, m->z, z1)) return 0;
    memcpy(za, m->z, sizeof(double) * (size_t)nz);
    *event = 1;
    return me_locate(m, t0, x0, za, t_new, x_new, z1);
}

/* integrate from t (the instance's time) to t + h with the inputs already set; 0, or 1 with
 * fail_fn / fail_status naming the FMI call that failed */
int me_advance(me_t *m, double t, double h) {
    int n = m->substeps;
    if (m->max_step > 0) {
        double need = ceil(h / m->max_step - 1e-9);
        if (need > n) n = (int)need;
    }
    double t_end = t + h, tiny = 1e-12 * fmax(1.0, fabs(t_end));
    double *x_new = m->work + 6 * m->nx;
    int k = 1;
    while (!m->terminated) {
        double target = k >= n ? t_end : t + k * h / n;
        if (m->next_defined && m->next_event <= m->t + tiny) {
            if (me_commit(m, m->t, m->x, EV_TIME)) return 1;
            continue;
        }
        if (m->t >= t_end - tiny) break;
        double stop = target, t_new;
        int kind = EV_NONE, state_event;
        if (m->next_defined && m->next_event <= target + tiny) {
            stop = target < m->next_event ? target : m->next_event;
            kind = EV_TIME;
        }
        if (me_rk4_step(m, stop, &t_new, x_new, &state_event)) return 1;
        if (state_event)
            kind = EV_STATE;
        else if (kind == EV_TIME && t_new < stop)
            kind = EV_NONE;
        if (me_commit(m, t_new, x_new, kind)) return 1;
        if (t_new >= target - tiny) k++;
    }
    return 0;
}

/* an input (or parameter) event at the current time: enter event mode, set the n discrete Real
 * values v at vr, event iteration, back to continuous time */
int me_input_event(me_t *m, int kind, const unsigned *vr, size_t n, const double *v) {
    if (m->terminated) return 0;
    me_log_event(m, m->t, kind);
    ME_TRY(ME_ENTER_EVENT, ((me_void_t)m->fn[ME_ENTER_EVENT])(m->c));
    if (n) {
        int s = m->version == 3 ? ((me_set_f64_t)m->fn[ME_SET_REAL])(m->c, vr, n, v, n)
                                : ((me_set_real2_t)m->fn[ME_SET_REAL])(m->c, vr, n, v);
        ME_TRY(ME_SET_REAL, s);
    }
    return me_event_iteration(m, 0);
}
