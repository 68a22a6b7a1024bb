/* Shared FMI 2.0 implementation (ME and CS in one binary) for the test FMUs.
 *
 * A model file defines, before including this header:
 *   N_REAL, N_INT, N_BOOL, N_STR, N_STATES, N_EVENT_INDICATORS,
 *   STATE_VR / DER_VR (arrays of N_STATES Real value references, if N_STATES > 0)
 * and the hooks
 *   static void model_reset(Model *m);           start values
 *   static void model_derivatives(Model *m);     r[DER_VR] and outputs from r[STATE_VR]
 *   static void model_indicators(Model *m, double z[]);
 *   static int  model_event(Model *m);           event update, returns 1 if states changed
 *   static int  model_step_event(Model *m);      1 to request event mode after a step
 *   static int  model_check(Model *m);           0 if parameters are valid (logs otherwise)
 *   static int  model_dirder(Model *m, const unsigned vu[], size_t nu,
 *                            const unsigned vk[], size_t nk, const double dvk[], double dvu[]);
 *                                                0 on success
 * The CS doStep integrates the continuous states with RK4 (m->i[NSUB_VR] sub-steps if
 * NSUB_VR is defined, else one) and fails when a state leaves [-X_LIMIT, X_LIMIT].
 * Optional: STOP_TIME(m) (doStep stops there: returns STOP_STATUS(m), Discard by default, with
 * fmi2Terminated true and fmi2LastSuccessfulTime the stop time; model_event may set m->terminated
 * for model exchange's terminateSimulation) and DISCRETE_INPUT(type, vr) (nonzero for the value
 * references of discrete inputs, which are refused in continuous-time mode).
 * Hooks for misbehaving FMUs (hazard.c), each the name of a function the model defines:
 * CHECK_TOKEN(m, guid) (nonzero: fmi2Instantiate returns NULL), ENTER_INIT_HOOK(m) and
 * STEP_HOOK(m, t, h) and SET_HOOK(m) (after fmi2SetReal has set its values) (a status other than
 * fmi2OK is returned as is).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define LOG_OK fmi2OK
#define LOG_ERROR fmi2Error
enum { MODE_INIT, MODE_EVENT, MODE_CONTINUOUS, MODE_STEP };
#ifndef STOP_STATUS
#define STOP_STATUS(m) fmi2Discard
#endif

#ifndef X_LIMIT
#define X_LIMIT 1e12
#endif

typedef struct {
    double r[N_REAL + 1];
    int i[N_INT + 1];
    int b[N_BOOL + 1];
    char s[N_STR + 1][128];
    double time;
    int next_event_defined;
    double next_event_time;
    int at_rest;
    int terminated;
    int mode; /* MODE_* below */
    int logging_on;
    char name[128];
    fmi2CallbackFunctions cb;
} Model;

static void log_msg(Model *m, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if (status == fmi2OK && !m->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    m->cb.logger(m->cb.componentEnvironment, m->name, status, category, "%s", buf);
}

static void model_reset(Model *m);
static void model_derivatives(Model *m);
static void model_indicators(Model *m, double z[]);
static int model_event(Model *m);
static int model_step_event(Model *m);
static int model_check(Model *m);
static int model_dirder(Model *m, const unsigned vu[], size_t nu, const unsigned vk[], size_t nk,
                        const double dvk[], double dvu[]);
#ifdef CHECK_TOKEN
static int CHECK_TOKEN(Model *m, const char *token);
#endif
#ifdef ENTER_INIT_HOOK
static int ENTER_INIT_HOOK(Model *m);
#endif
#ifdef STEP_HOOK
static int STEP_HOOK(Model *m, double t, double h);
#endif
#ifdef SET_HOOK
static int SET_HOOK(Model *m);
#endif

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    ((Model *)c)->logging_on = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean on) {
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->cb = *cb;
    m->logging_on = on;
    m->mode = type == fmi2ModelExchange ? MODE_INIT : MODE_STEP;
    strncpy(m->name, name, sizeof m->name - 1);
    model_reset(m);
#ifdef CHECK_TOKEN
    if (CHECK_TOKEN(m, guid)) { free(m); return NULL; }
#endif
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) {
    ((Model *)c)->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
#ifdef ENTER_INIT_HOOK
    return ENTER_INIT_HOOK((Model *)c);
#else
    return fmi2OK;
#endif
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = c;
    if (model_check(m)) return fmi2Error;
    if (m->mode == MODE_INIT) m->mode = MODE_EVENT;
    model_derivatives(m);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Model *m = c;
    m->time = 0;
    m->at_rest = 0;
    m->terminated = 0;
    m->next_event_defined = 0;
    model_reset(m);
    return fmi2OK;
}

#ifdef DISCRETE_INPUT
#define CHECK_DISCRETE(type, vr, fn)                                                             \
    if (m->mode == MODE_CONTINUOUS && DISCRETE_INPUT(type, vr)) {                                \
        log_msg(m, fmi2Error, "logStatusError", fn ": discrete input %u can only be set in "     \
                "initialization mode or event mode", (unsigned)(vr));                             \
        return fmi2Error;                                                                        \
    }
#else
#define CHECK_DISCRETE(type, vr, fn)
#endif

#define CHECK_VR(vr, n, kind)                                                          \
    if ((vr) >= (n)) {                                                                 \
        log_msg(m, fmi2Error, "logStatusError", "unknown " kind " value reference %u", \
                (unsigned)(vr));                                                       \
        return fmi2Error;                                                              \
    }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_REAL, "Real"); v[k] = m->r[vr[k]]; }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_INT, "Integer"); v[k] = m->i[vr[k]]; }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_BOOL, "Boolean"); v[k] = m->b[vr[k]]; }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_STR, "String"); v[k] = m->s[vr[k]]; }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_REAL, "Real"); CHECK_DISCRETE('r', vr[k], "fmi2SetReal"); m->r[vr[k]] = v[k]; }
    model_derivatives(m);
#ifdef SET_HOOK
    { fmi2Status hook = SET_HOOK(m); if (hook != fmi2OK) return hook; }
#endif
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_INT, "Integer"); CHECK_DISCRETE('i', vr[k], "fmi2SetInteger"); m->i[vr[k]] = v[k]; }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { CHECK_VR(vr[k], N_BOOL, "Boolean"); CHECK_DISCRETE('b', vr[k], "fmi2SetBoolean"); m->b[vr[k]] = v[k]; }
    model_derivatives(m);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) {
        CHECK_VR(vr[k], N_STR, "String");
        strncpy(m->s[vr[k]], v[k], 127);
        m->s[vr[k]][127] = 0;
    }
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    if (!*s) *s = malloc(sizeof(Model));
    memcpy(*s, c, sizeof(Model));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    memcpy(c, s, sizeof(Model));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    free(*s);
    *s = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    *size = sizeof(Model);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size) {
    memcpy(b, s, sizeof(Model));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s) {
    if (size != sizeof(Model)) return fmi2Error;
    if (!*s) *s = malloc(sizeof(Model));
    memcpy(*s, b, sizeof(Model));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vu[], size_t nu,
                                        const fmi2ValueReference vk[], size_t nk,
                                        const fmi2Real dvk[], fmi2Real dvu[]) {
    Model *m = c;
    if (model_dirder(m, vu, nu, vk, nk, dvk, dvu)) {
        log_msg(m, fmi2Error, "logStatusError", "directional derivatives not provided");
        return fmi2Error;
    }
    return fmi2OK;
}

/* ---- model exchange ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    ((Model *)c)->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Model *m = c;
    int changed = model_event(m);
    model_derivatives(m);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = m->terminated ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = m->next_event_defined;
    info->nextEventTime = m->next_event_time;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    ((Model *)c)->mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter,
                                       fmi2Boolean *term) {
    *enter = model_step_event((Model *)c) ? fmi2True : fmi2False;
    *term = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    Model *m = c;
    m->time = t;
    model_derivatives(m);
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Model *m = c;
    for (size_t k = 0; k < nx && k < N_STATES; k++) m->r[STATE_VR[k]] = x[k];
    model_derivatives(m);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Model *m = c;
    for (size_t k = 0; k < nx && k < N_STATES; k++) dx[k] = m->r[DER_VR[k]];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    model_indicators((Model *)c, z);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Model *m = c;
    for (size_t k = 0; k < nx && k < N_STATES; k++) x[k] = m->r[STATE_VR[k]];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    for (size_t k = 0; k < nx; k++) x[k] = 1.0;
    return fmi2OK;
}

/* ---- co-simulation ---- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    Model *m = c;
#ifdef NSUB_VR
    int nsub = m->i[NSUB_VR] > 0 ? m->i[NSUB_VR] : 1;
#else
    int nsub = 1;
#endif
    int stop = 0;
    if (m->terminated) {
        log_msg(m, fmi2Error, "logStatusError", "doStep after the simulation terminated");
        return fmi2Error;
    }
#ifdef STEP_HOOK
    { fmi2Status hook = STEP_HOOK(m, t, h); if (hook != fmi2OK) return hook; }
#endif
#ifdef STOP_TIME
    if (t + h > STOP_TIME(m) + 1e-12 * fabs(STOP_TIME(m))) {
        h = STOP_TIME(m) > t ? STOP_TIME(m) - t : 0.0;
        stop = 1;
    }
#endif
    double dt = h / nsub;
#if N_STATES > 0
    double x0[N_STATES], k1[N_STATES], k2[N_STATES], k3[N_STATES], k4[N_STATES];
    for (int s = 0; s < nsub; s++) {
        int j;
        for (j = 0; j < N_STATES; j++) x0[j] = m->r[STATE_VR[j]];
        model_derivatives(m);
        for (j = 0; j < N_STATES; j++) { k1[j] = m->r[DER_VR[j]]; m->r[STATE_VR[j]] = x0[j] + 0.5 * dt * k1[j]; }
        m->time = t + (s + 0.5) * dt;
        model_derivatives(m);
        for (j = 0; j < N_STATES; j++) { k2[j] = m->r[DER_VR[j]]; m->r[STATE_VR[j]] = x0[j] + 0.5 * dt * k2[j]; }
        model_derivatives(m);
        for (j = 0; j < N_STATES; j++) { k3[j] = m->r[DER_VR[j]]; m->r[STATE_VR[j]] = x0[j] + dt * k3[j]; }
        m->time = t + (s + 1) * dt;
        model_derivatives(m);
        for (j = 0; j < N_STATES; j++) {
            k4[j] = m->r[DER_VR[j]];
            m->r[STATE_VR[j]] = x0[j] + dt / 6.0 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
            if (!(fabs(m->r[STATE_VR[j]]) <= X_LIMIT)) {
                log_msg(m, fmi2Error, "logStatusError", "state %d left [-%g, %g] at t=%g", j,
                        X_LIMIT, X_LIMIT, m->time);
                return fmi2Error;
            }
        }
    }
#endif
    m->time = t + h;
    model_derivatives(m);
    if (stop) {
        m->terminated = 1;
        log_msg(m, LOG_OK, "logEvents", "terminated at t=%.12g", m->time);
        return STOP_STATUS(m);
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Model *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Model *)c)->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Error; }
