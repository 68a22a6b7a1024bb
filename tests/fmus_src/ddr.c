/* FMI 2.0 CS test FMU: kinematic differential-drive robot, RK4 with nsub sub-steps.
 * der(x) = r/2 (wR+wL) cos(theta), der(y) = r/2 (wR+wL) sin(theta), der(theta) = r/W (wR-wL)
 * (inputs omega_R = wR, omega_L = wL, as the ddr_kinematic model). */
#define N_REAL 10
#define N_INT 1
#define N_BOOL 0
#define N_STR 0
#define N_STATES 3
#define N_EVENT_INDICATORS 0
#define NSUB_VR 0
static const unsigned STATE_VR[] = {0, 1, 2};
static const unsigned DER_VR[] = {3, 4, 5};
#include "template.h"

enum { X, Y, THETA, DER_X, DER_Y, DER_THETA, WR, WL, R, W };

static void model_reset(Model *m) {
    m->r[X] = m->r[Y] = m->r[THETA] = 0.0;
    m->r[WR] = m->r[WL] = 0.0;
    m->r[R] = 0.05;
    m->r[W] = 0.3;
    m->i[0] = 1;
}

static void model_derivatives(Model *m) {
    double v = 0.5 * m->r[R] * (m->r[WR] + m->r[WL]);
    m->r[DER_X] = v * cos(m->r[THETA]);
    m->r[DER_Y] = v * sin(m->r[THETA]);
    m->r[DER_THETA] = m->r[R] / m->r[W] * (m->r[WR] - m->r[WL]);
}

static void model_indicators(Model *m, double z[]) {}
static int model_event(Model *m) { return 0; }
static int model_step_event(Model *m) { return 0; }

static int model_check(Model *m) {
    if (!(m->r[W] > 0)) {
        log_msg(m, LOG_ERROR, "logStatusError", "W must be > 0, got %g", m->r[W]);
        return 1;
    }
    return 0;
}

static int model_dirder(Model *m, const unsigned vu[], size_t nu, const unsigned vk[], size_t nk,
                        const double dvk[], double dvu[]) { return 1; }
