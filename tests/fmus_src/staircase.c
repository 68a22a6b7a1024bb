/* FMI 2.0 ME test FMU: staircase y = height*count with time events every period, its integral
 * der(x) = y, and one step event (completedIntegratorStep) at the first step with time >= t_step. */
#define N_REAL 6
#define N_INT 2
#define N_BOOL 1
#define N_STR 0
#define N_STATES 1
#define N_EVENT_INDICATORS 0
static const unsigned STATE_VR[] = {0};
static const unsigned DER_VR[] = {1};
#include "template.h"

enum { X, DER_X, Y, PERIOD, HEIGHT, T_STEP };
enum { COUNT, STEP_EVENTS };

static void model_reset(Model *m) {
    m->r[X] = 0.0;
    m->r[PERIOD] = 0.5;
    m->r[HEIGHT] = 1.0;
    m->r[T_STEP] = 0.73;
    m->i[COUNT] = 0;
    m->i[STEP_EVENTS] = 0;
    m->b[0] = 0;
}

static void model_derivatives(Model *m) {
    m->r[Y] = m->r[HEIGHT] * m->i[COUNT];
    m->r[DER_X] = m->r[Y];
}

static void model_indicators(Model *m, double z[]) {}

static int model_event(Model *m) {
    if (m->time >= (m->i[COUNT] + 1) * m->r[PERIOD] - 1e-10) {
        m->i[COUNT]++;
        log_msg(m, LOG_OK, "logEvents", "time event %d at t=%.12g", m->i[COUNT], m->time);
    }
    if (m->b[0] && m->i[STEP_EVENTS] == 0) {
        m->i[STEP_EVENTS] = 1;
        log_msg(m, LOG_OK, "logEvents", "step event at t=%.12g", m->time);
    }
    m->next_event_defined = 1;
    m->next_event_time = (m->i[COUNT] + 1) * m->r[PERIOD];
    return 0;
}

static int model_step_event(Model *m) {
    if (!m->b[0] && m->time >= m->r[T_STEP]) {
        m->b[0] = 1;
        return 1;
    }
    return 0;
}

static int model_check(Model *m) {
    if (!(m->r[PERIOD] > 0)) {
        log_msg(m, LOG_ERROR, "logStatusError", "period must be > 0, got %g", m->r[PERIOD]);
        return 1;
    }
    return 0;
}

static int model_dirder(Model *m, const unsigned vu[], size_t nu, const unsigned vk[], size_t nk,
                        const double dvk[], double dvu[]) { return 1; }
