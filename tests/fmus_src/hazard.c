/* FMI 2.0 / 3.0 (-DFMI3) CS test FMU that misbehaves on request (process isolation, issue 10):
 * der(x) = k*x + u as dahlquist.c, and Integer parameter mode with Real parameter at:
 *   0 healthy; in the first doStep from t >= at: 1 segfault (NULL write), 2 abort(), 3 an endless
 *   loop, 4 SIGBUS (reads a mapped file truncated underneath, as a truncated shared library does),
 *   5 returns Error, 8 exit(3); in fmi*SetReal / fmi*SetFloat64 at time >= at: 9 segfault, 10 returns
 *   Error; 6 fmi*EnterInitializationMode and 7 fmi*ExitInitializationMode
 *   return Error. fmi*Instantiate returns NULL when the GUID / instantiation token it is given is
 *   not HAZARD_TOKEN (logging both). */
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>
#define N_REAL 5
#define N_INT 1
#define N_BOOL 0
#define N_STR 0
#define N_STATES 1
#define N_EVENT_INDICATORS 0
#define X_LIMIT 1e6
#define HAZARD_TOKEN "{8c4e810f-0031-4a5b-9d2e-hazard000001}"
static const unsigned STATE_VR[] = {0};
static const unsigned DER_VR[] = {1};
#define CHECK_TOKEN check_token
#define ENTER_INIT_HOOK enter_init
#define STEP_HOOK step_hook
#define SET_HOOK set_hook
#include "template.h"

enum { X, DER_X, K, U, AT };

static int fail(Model *m, const char *where) {
    log_msg(m, LOG_ERROR, "logStatusError", "%s fails on purpose (mode %d)", where, m->i[0]);
    return LOG_ERROR;
}

static int check_token(Model *m, const char *token) {
    if (token && strcmp(token, HAZARD_TOKEN) == 0) return 0;
    log_msg(m, LOG_ERROR, "logStatusError", "wrong GUID / instantiation token %s, expected %s",
            token ? token : "(null)", HAZARD_TOKEN);
    return 1;
}

static void bus_error(void) {
    FILE *f = tmpfile();
    int fd = fileno(f);
    if (ftruncate(fd, 4096)) abort();
    volatile char *p = mmap(NULL, 4096, PROT_READ, MAP_SHARED, fd, 0);
    if (ftruncate(fd, 0)) abort();
    (void)p[0];
}

static int enter_init(Model *m) { return m->i[0] == 6 ? fail(m, "EnterInitializationMode") : LOG_OK; }

static int step_hook(Model *m, double t, double h) {
    if (t < m->r[AT] - 1e-12) return LOG_OK;
    switch (m->i[0]) {
    case 1: { volatile int *nowhere = NULL; *nowhere = 1; break; }
    case 2: abort();
    case 3: { volatile unsigned long spin = 0; for (;;) spin++; }
    case 4: bus_error(); break;
    case 5: return fail(m, "doStep");
    case 8: exit(3);
    }
    return LOG_OK;
}

static int set_hook(Model *m) {
    if (m->time < m->r[AT] - 1e-12) return LOG_OK;
    switch (m->i[0]) {
    case 9: { volatile int *nowhere = NULL; *nowhere = 1; break; }
    case 10: return fail(m, "SetReal");
    }
    return LOG_OK;
}

static void model_reset(Model *m) {
    m->r[X] = 1.0;
    m->r[K] = -1.0;
    m->r[U] = 0.0;
    m->r[AT] = 0.0;
    m->i[0] = 0;
}

static void model_derivatives(Model *m) { m->r[DER_X] = m->r[K] * m->r[X] + m->r[U]; }
static void model_indicators(Model *m, double z[]) {}
static int model_event(Model *m) { return 0; }
static int model_step_event(Model *m) { return 0; }
static int model_check(Model *m) { return m->i[0] == 7 ? fail(m, "ExitInitializationMode") != LOG_OK : 0; }
static int model_dirder(Model *m, const unsigned vu[], size_t nu, const unsigned vk[], size_t nk,
                        const double dvk[], double dvu[]) { return 1; }
