/* FMI 2.0 CS test FMU with direct feedthrough and directional derivatives:
 * y = gain*u1 (depends on u1), z = integral of u2 (no feedthrough), w = u1*u2 (depends on all). */
#define N_REAL 7
#define N_INT 0
#define N_BOOL 0
#define N_STR 0
#define N_STATES 1
#define N_EVENT_INDICATORS 0
static const unsigned STATE_VR[] = {3};
static const unsigned DER_VR[] = {4};
#include "template.h"

enum { U1, U2, Y, Z, DER_Z, GAIN, W };

static void model_reset(Model *m) {
    m->r[U1] = 0.0;
    m->r[U2] = 0.0;
    m->r[Z] = 0.0;
    m->r[GAIN] = 2.0;
}

static void model_derivatives(Model *m) {
    m->r[Y] = m->r[GAIN] * m->r[U1];
    m->r[W] = m->r[U1] * m->r[U2];
    m->r[DER_Z] = m->r[U2];
}

static void model_indicators(Model *m, double z[]) {}
static int model_event(Model *m) { return 0; }
static int model_step_event(Model *m) { return 0; }
static int model_check(Model *m) { return 0; }

static int model_dirder(Model *m, const unsigned vu[], size_t nu, const unsigned vk[], size_t nk,
                        const double dvk[], double dvu[]) {
    double d[N_REAL] = {0};
    for (size_t k = 0; k < nk; k++) {
        if (vk[k] >= N_REAL) return 1;
        d[vk[k]] = dvk[k];
    }
    for (size_t k = 0; k < nu; k++) {
        switch (vu[k]) {
            case Y: dvu[k] = m->r[GAIN] * d[U1]; break;
            case W: dvu[k] = m->r[U2] * d[U1] + m->r[U1] * d[U2]; break;
            case DER_Z: dvu[k] = d[U2]; break;
            case Z: dvu[k] = d[Z]; break;
            default: return 1;
        }
    }
    return 0;
}
