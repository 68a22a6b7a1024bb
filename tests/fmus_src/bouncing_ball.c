/* FMI 2.0 ME test FMU: bouncing ball with a state event (indicator h). */
#define N_REAL 7
#define N_INT 1
#define N_BOOL 0
#define N_STR 0
#define N_STATES 2
#define N_EVENT_INDICATORS 1
static const unsigned STATE_VR[] = {0, 2};
static const unsigned DER_VR[] = {1, 3};
#include "template.h"

enum { H, DER_H, V, DER_V, G, E, V_MIN };

static void model_reset(Model *m) {
    m->r[H] = 1.0;
    m->r[V] = 0.0;
    m->r[G] = 9.81;
    m->r[E] = 0.7;
    m->r[V_MIN] = 0.1;
    m->i[0] = 0;
}

static void model_derivatives(Model *m) {
    m->r[DER_H] = m->r[V];
    m->r[DER_V] = m->at_rest ? 0.0 : -m->r[G];
}

static void model_indicators(Model *m, double z[]) { z[0] = m->at_rest ? 1.0 : m->r[H]; }

static int model_event(Model *m) {
    if (!m->at_rest && m->r[H] <= 0 && m->r[V] < 0) {
        m->r[H] = 0.0;
        m->r[V] = -m->r[E] * m->r[V];
        m->i[0]++;
        log_msg(m, LOG_OK, "logEvents", "bounce %d at t=%.12g", m->i[0], m->time);
        if (m->r[V] < m->r[V_MIN]) {
            m->r[V] = 0.0;
            m->at_rest = 1;
        }
        return 1;
    }
    return 0;
}

static int model_step_event(Model *m) { return 0; }

static int model_check(Model *m) {
    if (!(m->r[E] >= 0 && m->r[E] <= 1)) {
        log_msg(m, LOG_ERROR, "logStatusError", "e must be in [0, 1], got %g", m->r[E]);
        return 1;
    }
    return 0;
}

static int model_dirder(Model *m, const unsigned vu[], size_t nu, const unsigned vk[], size_t nk,
                        const double dvk[], double dvu[]) { return 1; }
