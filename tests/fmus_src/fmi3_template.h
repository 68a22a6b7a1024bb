/* Shared FMI 3.0 implementation (ME and CS in one binary) of the test models; the same model
 * hooks as fmi2_template.h. Value references: Float64 k -> r[k], Int32 100+k -> i[k],
 * Boolean 200+k -> b[k], String 300+k -> s[k]. Functions the tests never use (other types,
 * clocks, scheduled execution, ...) are exported as stubs returning fmi3Error so that any
 * importer can bind the full API. STOP_TIME(m) and DISCRETE_INPUT(type, vr) as in fmi2_template.h:
 * doStep stops at STOP_TIME with terminateSimulation, earlyReturn and lastSuccessfulTime set; with
 * EARLY_TIME(m), a doStep over that time returns early there (earlyReturn, no termination).
 * Hooks as in fmi2_template.h: CHECK_TOKEN(m, token), ENTER_INIT_HOOK(m), STEP_HOOK(m, t, h),
 * SET_HOOK(m) (after fmi3SetFloat64). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3PlatformTypes.h"
#include "fmi3FunctionTypes.h"

#define LOG_OK fmi3OK
#define LOG_ERROR fmi3Error
#define VR_INT 100
#define VR_BOOL 200
#define VR_STR 300
enum { MODE_INIT, MODE_EVENT, MODE_CONTINUOUS, MODE_STEP };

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
    int mode;
    int logging_on;
    char name[128];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
} Model;

static void log_msg(Model *m, fmi3Status status, const char *category, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if ((status == fmi3OK && !m->logging_on) || !m->logger) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    m->logger(m->env, status, category, buf);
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

const char *fmi3GetVersion(void) { return "3.0"; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    ((Model *)c)->logging_on = on;
    return fmi3OK;
}

static Model *instantiate(fmi3String name, fmi3Boolean on, fmi3InstanceEnvironment env,
                          fmi3LogMessageCallback logger, int cs) {
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->mode = cs ? MODE_STEP : MODE_INIT;
    m->env = env;
    m->logger = logger;
    m->logging_on = on;
    strncpy(m->name, name, sizeof m->name - 1);
    model_reset(m);
    return m;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                          fmi3Boolean visible, fmi3Boolean on,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback logger) {
    Model *m = instantiate(name, on, env, logger, 0);
#ifdef CHECK_TOKEN
    if (m && CHECK_TOKEN(m, token)) { free(m); return NULL; }
#endif
    return m;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res,
                                         fmi3Boolean visible, fmi3Boolean on, fmi3Boolean event_mode,
                                         fmi3Boolean early_return, const fmi3ValueReference req[],
                                         size_t nreq, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logger,
                                         fmi3IntermediateUpdateCallback update) {
    Model *m = instantiate(name, on, env, logger, 1);
#ifdef CHECK_TOKEN
    if (m && CHECK_TOKEN(m, token)) { free(m); return NULL; }
#endif
    return m;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0,
                                       fmi3Boolean sd, fmi3Float64 t1) {
    ((Model *)c)->time = t0;
#ifdef ENTER_INIT_HOOK
    return ENTER_INIT_HOOK((Model *)c);
#else
    return fmi3OK;
#endif
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Model *m = c;
    if (model_check(m)) return fmi3Error;
    if (m->mode == MODE_INIT) m->mode = MODE_EVENT;
    model_derivatives(m);
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    ((Model *)c)->mode = MODE_EVENT;
    return fmi3OK;
}
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance c) {
    Model *m = c;
    m->time = 0;
    m->at_rest = 0;
    m->terminated = 0;
    m->next_event_defined = 0;
    model_reset(m);
    return fmi3OK;
}

#ifdef DISCRETE_INPUT
#define CHECK_DISCRETE(type, vr, fn)                                                             \
    if (m->mode == MODE_CONTINUOUS && DISCRETE_INPUT(type, vr)) {                                \
        log_msg(m, fmi3Error, "logStatusError", fn ": discrete input %u can only be set in "     \
                "initialization mode or event mode", (unsigned)(vr));                             \
        return fmi3Error;                                                                        \
    }
#else
#define CHECK_DISCRETE(type, vr, fn)
#endif

#define RANGE(vr, base, n, kind)                                                         \
    if ((vr) < (base) || (vr) >= (base) + (n)) {                                         \
        log_msg(m, fmi3Error, "logStatusError", "unknown " kind " value reference %u",   \
                (unsigned)(vr));                                                         \
        return fmi3Error;                                                                \
    }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], 0, N_REAL, "Float64"); v[k] = m->r[vr[k]]; }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], VR_INT, N_INT, "Int32"); v[k] = m->i[vr[k] - VR_INT]; }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Boolean v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], VR_BOOL, N_BOOL, "Boolean"); v[k] = m->b[vr[k] - VR_BOOL]; }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3String v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], VR_STR, N_STR, "String"); v[k] = m->s[vr[k] - VR_STR]; }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], 0, N_REAL, "Float64"); CHECK_DISCRETE('r', vr[k], "fmi3SetFloat64"); m->r[vr[k]] = v[k]; }
    model_derivatives(m);
#ifdef SET_HOOK
    { fmi3Status hook = SET_HOOK(m); if (hook != fmi3OK) return hook; }
#endif
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], VR_INT, N_INT, "Int32"); CHECK_DISCRETE('i', vr[k], "fmi3SetInt32"); m->i[vr[k] - VR_INT] = v[k]; }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Boolean v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) { RANGE(vr[k], VR_BOOL, N_BOOL, "Boolean"); CHECK_DISCRETE('b', vr[k], "fmi3SetBoolean"); m->b[vr[k] - VR_BOOL] = v[k]; }
    model_derivatives(m);
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3String v[], size_t nv) {
    Model *m = c;
    for (size_t k = 0; k < n; k++) {
        RANGE(vr[k], VR_STR, N_STR, "String");
        strncpy(m->s[vr[k] - VR_STR], v[k], 127);
        m->s[vr[k] - VR_STR][127] = 0;
    }
    return fmi3OK;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) {
    if (!*s) *s = malloc(sizeof(Model));
    memcpy(*s, c, sizeof(Model));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) {
    memcpy(c, s, sizeof(Model));
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) {
    free(*s);
    *s = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *size) {
    *size = sizeof(Model);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t size) {
    memcpy(b, s, sizeof(Model));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t size, fmi3FMUState *s) {
    if (size != sizeof(Model)) return fmi3Error;
    if (!*s) *s = malloc(sizeof(Model));
    memcpy(*s, b, sizeof(Model));
    return fmi3OK;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference vu[], size_t nu,
                                        const fmi3ValueReference vk[], size_t nk, const fmi3Float64 seed[],
                                        size_t ns, fmi3Float64 sens[], size_t nsens) {
    Model *m = c;
    if (model_dirder(m, vu, nu, vk, nk, seed, sens)) {
        log_msg(m, fmi3Error, "logStatusError", "directional derivatives not provided");
        return fmi3Error;
    }
    return fmi3OK;
}

/* ---- model exchange ---- */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *again, fmi3Boolean *term,
                                    fmi3Boolean *nominals, fmi3Boolean *values, fmi3Boolean *defined,
                                    fmi3Float64 *next) {
    Model *m = c;
    int changed = model_event(m);
    model_derivatives(m);
    *again = fmi3False;
    *term = m->terminated ? fmi3True : fmi3False;
    *nominals = fmi3False;
    *values = changed ? fmi3True : fmi3False;
    *defined = m->next_event_defined ? fmi3True : fmi3False;
    *next = m->next_event_time;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    ((Model *)c)->mode = MODE_CONTINUOUS;
    return fmi3OK;
}
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return fmi3OK; }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enter, fmi3Boolean *term) {
    *enter = model_step_event((Model *)c) ? fmi3True : fmi3False;
    *term = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) {
    Model *m = c;
    m->time = t;
    model_derivatives(m);
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Model *m = c;
    for (size_t k = 0; k < nx && k < N_STATES; k++) m->r[STATE_VR[k]] = x[k];
    model_derivatives(m);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Model *m = c;
    for (size_t k = 0; k < nx && k < N_STATES; k++) dx[k] = m->r[DER_VR[k]];
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    model_indicators((Model *)c, z);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Model *m = c;
    for (size_t k = 0; k < nx && k < N_STATES; k++) x[k] = m->r[STATE_VR[k]];
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    for (size_t k = 0; k < nx; k++) x[k] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    *n = N_EVENT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    *n = N_STATES;
    return fmi3OK;
}

/* ---- co-simulation ---- */

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet, fmi3Boolean *event,
                      fmi3Boolean *term, fmi3Boolean *early, fmi3Float64 *last) {
    Model *m = c;
#ifdef NSUB_VR
    int nsub = m->i[NSUB_VR] > 0 ? m->i[NSUB_VR] : 1;
#else
    int nsub = 1;
#endif
    int stop = 0, returned_early = 0;
    *event = *term = *early = fmi3False;
    *last = t;
    if (m->terminated) {
        log_msg(m, fmi3Error, "logStatusError", "doStep after the simulation terminated");
        return fmi3Error;
    }
#ifdef STEP_HOOK
    { fmi3Status hook = STEP_HOOK(m, t, h); if (hook != fmi3OK) return hook; }
#endif
#ifdef STOP_TIME
    if (t + h > STOP_TIME(m) + 1e-12 * fabs(STOP_TIME(m))) {
        h = STOP_TIME(m) > t ? STOP_TIME(m) - t : 0.0;
        stop = 1;
    }
#endif
#ifdef EARLY_TIME
    if (t < EARLY_TIME(m) - 1e-12 && t + h > EARLY_TIME(m) + 1e-12 * fabs(EARLY_TIME(m))) {
        h = EARLY_TIME(m) - t;
        returned_early = 1;
        stop = 0;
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
                log_msg(m, fmi3Error, "logStatusError", "state %d left [-%g, %g] at t=%g", j,
                        X_LIMIT, X_LIMIT, m->time);
                return fmi3Error;
            }
        }
    }
#endif
    m->time = t + h;
    *last = m->time;
    model_derivatives(m);
    if (stop) {
        m->terminated = 1;
        *term = *early = fmi3True;
        log_msg(m, LOG_OK, "logEvents", "terminated at t=%.12g", m->time);
    }
    if (returned_early) {
        *early = fmi3True;
        log_msg(m, LOG_OK, "logEvents", "returned early at t=%.12g", m->time);
    }
    return fmi3OK;
}

/* ---- unused parts of the API ---- */

#define STUB(name) int name(void) { return fmi3Error; }
STUB(fmi3InstantiateScheduledExecution)
STUB(fmi3EnterConfigurationMode) STUB(fmi3ExitConfigurationMode) STUB(fmi3EvaluateDiscreteStates)
STUB(fmi3GetFloat32) STUB(fmi3SetFloat32) STUB(fmi3GetInt8) STUB(fmi3SetInt8) STUB(fmi3GetUInt8)
STUB(fmi3SetUInt8) STUB(fmi3GetInt16) STUB(fmi3SetInt16) STUB(fmi3GetUInt16) STUB(fmi3SetUInt16)
STUB(fmi3GetUInt32) STUB(fmi3SetUInt32) STUB(fmi3GetInt64) STUB(fmi3SetInt64) STUB(fmi3GetUInt64)
STUB(fmi3SetUInt64) STUB(fmi3GetBinary) STUB(fmi3SetBinary) STUB(fmi3GetClock) STUB(fmi3SetClock)
STUB(fmi3GetNumberOfVariableDependencies) STUB(fmi3GetVariableDependencies)
STUB(fmi3GetAdjointDerivative) STUB(fmi3GetOutputDerivatives) STUB(fmi3ActivateModelPartition)
STUB(fmi3GetIntervalDecimal) STUB(fmi3GetIntervalFraction) STUB(fmi3GetShiftDecimal)
STUB(fmi3GetShiftFraction) STUB(fmi3SetIntervalDecimal) STUB(fmi3SetIntervalFraction)
STUB(fmi3SetShiftDecimal) STUB(fmi3SetShiftFraction)
