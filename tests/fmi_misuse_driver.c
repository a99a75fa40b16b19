/* FMI 2.0 misuse driver: every fmi2 function in every reachable wrong
 * state, NULL arguments, invalid value references, NaN/Inf, zero/negative steps,
 * a step after an error, free after an error, and many instances in threads.
 * dlopen()s the FMU's shared library directly so that it can run under valgrind
 * memcheck without the noise of a Python interpreter.
 *
 * usage: fmi_misuse_driver SO GUID RESOURCE_URI VR_INPUT VR_OUTPUT VR_PARAM|-1 [THREADS]
 * Prints one line per failed expectation and "misuse driver: N checks, 0 failures";
 * exits 1 on any failure. Built and run by tests/test_fmu_valgrind.py.
 */
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* ---- the library ---- */

#define FN(name) static name##TYPE *p_##name;
FN(fmi2GetTypesPlatform) FN(fmi2GetVersion) FN(fmi2SetDebugLogging) FN(fmi2Instantiate)
FN(fmi2FreeInstance) FN(fmi2SetupExperiment) FN(fmi2EnterInitializationMode)
FN(fmi2ExitInitializationMode) FN(fmi2Terminate) FN(fmi2Reset) FN(fmi2GetReal)
FN(fmi2GetInteger) FN(fmi2GetBoolean) FN(fmi2GetString) FN(fmi2SetReal) FN(fmi2SetInteger)
FN(fmi2SetBoolean) FN(fmi2SetString) FN(fmi2GetFMUstate) FN(fmi2SetFMUstate)
FN(fmi2FreeFMUstate) FN(fmi2SerializedFMUstateSize) FN(fmi2SerializeFMUstate)
FN(fmi2DeSerializeFMUstate) FN(fmi2GetDirectionalDerivative) FN(fmi2SetRealInputDerivatives)
FN(fmi2GetRealOutputDerivatives) FN(fmi2DoStep) FN(fmi2CancelStep) FN(fmi2GetStatus)
FN(fmi2GetRealStatus) FN(fmi2GetIntegerStatus) FN(fmi2GetBooleanStatus)
FN(fmi2GetStringStatus)
#undef FN

static const char *GUID, *URI;
static fmi2ValueReference VR_IN, VR_OUT;
static long VR_PARAM;
static int checks, failures;

#define CHECK(cond, ...)                                                     \
    do {                                                                     \
        checks++;                                                            \
        if (!(cond)) {                                                       \
            failures++;                                                      \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                      \
            printf(__VA_ARGS__);                                             \
            printf("\n");                                                    \
        }                                                                    \
    } while (0)

/* ---- logger: remembers the last error message ---- */

static __thread char last_error[1024];
static __thread int n_errors;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)name;
    (void)category;
    char buf[1024];
    va_list ap;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    if (status >= fmi2Error) {
        n_errors++;
        snprintf(last_error, sizeof last_error, "%s", buf);
    }
}

static void clear_log(void) {
    last_error[0] = 0;
    n_errors = 0;
}

static const fmi2CallbackFunctions CALLBACKS = {logger, NULL, NULL, NULL, NULL};

static fmi2Component inst(const char *name) {
    return p_fmi2Instantiate(name, fmi2CoSimulation, GUID, URI, &CALLBACKS, fmi2False,
                             fmi2False);
}

/* ---- states ---- */

enum { S_INST, S_INIT, S_STEP, S_TERM, S_ERROR, N_STATES };
static const char *STATE_NAMES[N_STATES] = {"Instantiated", "InitializationMode",
                                            "StepComplete", "Terminated", "Error"};
#define A_ALL 0x1f
#define B(s) (1 << (s))

static void drive(fmi2Component c, int state) {
    if (state >= S_INIT) {
        CHECK(p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
        CHECK(p_fmi2EnterInitializationMode(c) == fmi2OK, "enter init");
    }
    if (state >= S_STEP) CHECK(p_fmi2ExitInitializationMode(c) == fmi2OK, "exit init");
    if (state == S_TERM) CHECK(p_fmi2Terminate(c) == fmi2OK, "terminate");
    if (state == S_ERROR) {
        fmi2Real nan = NAN;
        CHECK(p_fmi2SetReal(c, &VR_IN, 1, &nan) == fmi2Error, "NaN must be refused");
    }
}

/* ---- the function table: each call with valid-looking arguments ---- */

static fmi2FMUstate saved; /* a state taken in StepComplete before the call */

static fmi2Status c_debug(fmi2Component c) { return p_fmi2SetDebugLogging(c, fmi2True, 0, NULL); }
static fmi2Status c_setup(fmi2Component c) {
    return p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
}
static fmi2Status c_enter(fmi2Component c) { return p_fmi2EnterInitializationMode(c); }
static fmi2Status c_exit(fmi2Component c) { return p_fmi2ExitInitializationMode(c); }
static fmi2Status c_term(fmi2Component c) { return p_fmi2Terminate(c); }
static fmi2Status c_reset(fmi2Component c) { return p_fmi2Reset(c); }
static fmi2Status c_get_real(fmi2Component c) {
    fmi2Real v;
    return p_fmi2GetReal(c, &VR_OUT, 1, &v);
}
static fmi2Status c_get_int(fmi2Component c) { return p_fmi2GetInteger(c, NULL, 0, NULL); }
static fmi2Status c_get_bool(fmi2Component c) { return p_fmi2GetBoolean(c, NULL, 0, NULL); }
static fmi2Status c_get_str(fmi2Component c) { return p_fmi2GetString(c, NULL, 0, NULL); }
static fmi2Status c_set_real(fmi2Component c) {
    fmi2Real v = 0.25;
    return p_fmi2SetReal(c, &VR_IN, 1, &v);
}
static fmi2Status c_set_int(fmi2Component c) { return p_fmi2SetInteger(c, NULL, 0, NULL); }
static fmi2Status c_set_bool(fmi2Component c) { return p_fmi2SetBoolean(c, NULL, 0, NULL); }
static fmi2Status c_set_str(fmi2Component c) { return p_fmi2SetString(c, NULL, 0, NULL); }
static fmi2Status c_get_state(fmi2Component c) {
    fmi2FMUstate s = NULL;
    fmi2Status r = p_fmi2GetFMUstate(c, &s);
    if (s) p_fmi2FreeFMUstate(c, &s);
    return r;
}
static fmi2Status c_set_state(fmi2Component c) { return p_fmi2SetFMUstate(c, saved); }
static fmi2Status c_free_state(fmi2Component c) { return p_fmi2FreeFMUstate(c, &saved); }
static fmi2Status c_ser_size(fmi2Component c) {
    size_t n = 0;
    return p_fmi2SerializedFMUstateSize(c, saved, &n);
}
static fmi2Status c_dir(fmi2Component c) {
    fmi2Real dv = 1.0, out = 0.0;
    return p_fmi2GetDirectionalDerivative(c, &VR_OUT, 1, &VR_IN, 1, &dv, &out);
}
static fmi2Status c_in_der(fmi2Component c) {
    fmi2Integer order = 1;
    fmi2Real v = 0.0;
    return p_fmi2SetRealInputDerivatives(c, &VR_IN, 1, &order, &v);
}
static fmi2Status c_out_der(fmi2Component c) {
    fmi2Integer order = 1;
    fmi2Real v = 0.0;
    return p_fmi2GetRealOutputDerivatives(c, &VR_OUT, 1, &order, &v);
}
static fmi2Status c_step(fmi2Component c) { return p_fmi2DoStep(c, 0.0, 0.01, fmi2True); }
static fmi2Status c_cancel(fmi2Component c) { return p_fmi2CancelStep(c); }
static fmi2Status c_status(fmi2Component c) {
    fmi2Status s;
    return p_fmi2GetStatus(c, fmi2DoStepStatus, &s);
}
static fmi2Status c_rstatus(fmi2Component c) {
    fmi2Real t;
    return p_fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t);
}
static fmi2Status c_istatus(fmi2Component c) {
    fmi2Integer v;
    return p_fmi2GetIntegerStatus(c, fmi2DoStepStatus, &v);
}
static fmi2Status c_bstatus(fmi2Component c) {
    fmi2Boolean v;
    return p_fmi2GetBooleanStatus(c, fmi2Terminated, &v);
}
static fmi2Status c_sstatus(fmi2Component c) {
    fmi2String v;
    return p_fmi2GetStringStatus(c, fmi2PendingStatus, &v);
}

struct fn {
    const char *name;
    fmi2Status (*call)(fmi2Component);
    int allowed; /* states in which the standard allows the call */
    int optional; /* may refuse in an allowed state (unsupported feature): error + message */
};

/* Allowed states per FMI 2.0 CS (§4.2.4 state table), restricted to the states a
 * synchronous master reaches (StepInProgress/Failed/Canceled never occur here). */
static const struct fn FUNCS[] = {
    {"fmi2SetDebugLogging", c_debug, A_ALL, 0},
    {"fmi2SetupExperiment", c_setup, B(S_INST), 0},
    {"fmi2EnterInitializationMode", c_enter, B(S_INST), 0},
    {"fmi2ExitInitializationMode", c_exit, B(S_INIT), 0},
    {"fmi2Terminate", c_term, B(S_STEP), 0},
    {"fmi2Reset", c_reset, A_ALL, 0},
    {"fmi2GetReal", c_get_real, B(S_INIT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), 0},
    {"fmi2GetInteger", c_get_int, B(S_INIT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), 0},
    {"fmi2GetBoolean", c_get_bool, B(S_INIT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), 0},
    {"fmi2GetString", c_get_str, B(S_INIT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), 0},
    {"fmi2SetReal", c_set_real, B(S_INST) | B(S_INIT) | B(S_STEP), 0},
    {"fmi2SetInteger", c_set_int, B(S_INST) | B(S_INIT) | B(S_STEP), 0},
    {"fmi2SetBoolean", c_set_bool, B(S_INST) | B(S_INIT) | B(S_STEP), 0},
    {"fmi2SetString", c_set_str, B(S_INST) | B(S_INIT) | B(S_STEP), 0},
    {"fmi2GetFMUstate", c_get_state, B(S_INST) | B(S_INIT) | B(S_STEP) | B(S_TERM), 0},
    {"fmi2SetFMUstate", c_set_state, A_ALL, 0},
    {"fmi2FreeFMUstate", c_free_state, A_ALL, 0},
    {"fmi2SerializedFMUstateSize", c_ser_size, A_ALL, 0},
    {"fmi2GetDirectionalDerivative", c_dir, B(S_INIT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), 1},
    {"fmi2SetRealInputDerivatives", c_in_der, B(S_INST) | B(S_INIT) | B(S_STEP), 1},
    {"fmi2GetRealOutputDerivatives", c_out_der, B(S_STEP) | B(S_TERM) | B(S_ERROR), 1},
    {"fmi2DoStep", c_step, B(S_STEP), 0},
    {"fmi2CancelStep", c_cancel, 0, 0},
    {"fmi2GetStatus", c_status, B(S_STEP) | B(S_TERM), 1},
    {"fmi2GetRealStatus", c_rstatus, B(S_STEP) | B(S_TERM), 1},
    {"fmi2GetIntegerStatus", c_istatus, B(S_STEP) | B(S_TERM), 1},
    {"fmi2GetBooleanStatus", c_bstatus, B(S_STEP) | B(S_TERM), 1},
    {"fmi2GetStringStatus", c_sstatus, B(S_STEP) | B(S_TERM), 1},
};
#define N_FUNCS (sizeof FUNCS / sizeof FUNCS[0])

static void state_matrix(void) {
    for (size_t f = 0; f < N_FUNCS; f++) {
        for (int s = 0; s < N_STATES; s++) {
            fmi2Component c = inst("matrix");
            CHECK(c != NULL, "instantiate");
            if (!c) return;
            /* a saved state from StepComplete, then back to the state under test */
            drive(c, S_STEP);
            saved = NULL;
            CHECK(p_fmi2GetFMUstate(c, &saved) == fmi2OK && saved, "GetFMUstate");
            CHECK(p_fmi2Reset(c) == fmi2OK, "reset");
            drive(c, s);
            clear_log();
            fmi2Status r = FUNCS[f].call(c);
            int allowed = FUNCS[f].allowed & B(s);
            if (allowed) {
                if (FUNCS[f].optional && r >= fmi2Discard) {
                    CHECK(n_errors > 0 || r == fmi2Discard,
                          "%s in %s: refused (%d) without a message", FUNCS[f].name,
                          STATE_NAMES[s], r);
                    CHECK(!strstr(last_error, "Illegal call sequence"),
                          "%s in %s is allowed, got: %s", FUNCS[f].name, STATE_NAMES[s],
                          last_error);
                } else {
                    CHECK(r <= fmi2Warning, "%s in %s: %d, want OK (%s)", FUNCS[f].name,
                          STATE_NAMES[s], r, last_error);
                }
            } else {
                CHECK(r == fmi2Error, "%s in %s: %d, want fmi2Error", FUNCS[f].name,
                      STATE_NAMES[s], r);
                CHECK(strstr(last_error, "Illegal call sequence") != NULL,
                      "%s in %s: message '%s'", FUNCS[f].name, STATE_NAMES[s], last_error);
                /* an illegal call changes nothing: StepComplete still steps */
                if (s == S_STEP) {
                    CHECK(p_fmi2DoStep(c, 0.0, 0.01, fmi2True) == fmi2OK,
                          "%s in %s left the instance unusable", FUNCS[f].name,
                          STATE_NAMES[s]);
                }
            }
            if (saved) p_fmi2FreeFMUstate(c, &saved);
            p_fmi2FreeInstance(c); /* allowed in every state, errors included */
        }
    }
}

static void null_component(void) {
    fmi2Real v = 0;
    fmi2FMUstate s = NULL;
    size_t n = 0;
    for (size_t f = 0; f < N_FUNCS; f++) {
        saved = NULL;
        CHECK(FUNCS[f].call(NULL) >= fmi2Error, "%s(NULL) must fail", FUNCS[f].name);
    }
    CHECK(p_fmi2GetReal(NULL, &VR_OUT, 1, &v) >= fmi2Error, "GetReal(NULL)");
    CHECK(p_fmi2GetFMUstate(NULL, &s) >= fmi2Error, "GetFMUstate(NULL)");
    CHECK(p_fmi2SerializedFMUstateSize(NULL, NULL, &n) >= fmi2Error, "size(NULL)");
    p_fmi2FreeInstance(NULL); /* must not crash */
    CHECK(strcmp(p_fmi2GetTypesPlatform(), "default") == 0, "types platform");
    CHECK(strcmp(p_fmi2GetVersion(), "2.0") == 0, "version");
}

static void bad_instantiate(void) {
    fmi2CallbackFunctions no_logger = {NULL, NULL, NULL, NULL, NULL};
    CHECK(p_fmi2Instantiate("x", fmi2CoSimulation, GUID, URI, NULL, 0, 0) == NULL,
          "NULL callbacks");
    CHECK(p_fmi2Instantiate("x", fmi2CoSimulation, GUID, URI, &no_logger, 0, 0) == NULL,
          "NULL logger");
    clear_log();
    CHECK(p_fmi2Instantiate(NULL, fmi2CoSimulation, GUID, URI, &CALLBACKS, 0, 0) == NULL,
          "NULL name");
    CHECK(p_fmi2Instantiate("", fmi2CoSimulation, GUID, URI, &CALLBACKS, 0, 0) == NULL,
          "empty name");
    clear_log();
    CHECK(p_fmi2Instantiate("x", fmi2CoSimulation, NULL, URI, &CALLBACKS, 0, 0) == NULL,
          "NULL GUID");
    CHECK(n_errors > 0, "NULL GUID logged");
    clear_log();
    CHECK(p_fmi2Instantiate("x", fmi2CoSimulation, "{bad}", URI, &CALLBACKS, 0, 0) == NULL,
          "wrong GUID");
    CHECK(strstr(last_error, "GUID") != NULL, "wrong GUID logged: %s", last_error);
    clear_log();
    CHECK(p_fmi2Instantiate("x", fmi2ModelExchange, GUID, URI, &CALLBACKS, 0, 0) == NULL,
          "model exchange");
    CHECK(n_errors > 0, "model exchange logged");
    /* odd resource locations still find the fleet next to the binary */
    const char *uris[] = {NULL, "", "file:///nonexistent/", "not a uri %s %n"};
    for (size_t i = 0; i < sizeof uris / sizeof uris[0]; i++) {
        fmi2Component c =
            p_fmi2Instantiate("x", fmi2CoSimulation, GUID, uris[i], &CALLBACKS, 0, 0);
        CHECK(c != NULL, "resource location %s", uris[i] ? uris[i] : "NULL");
        if (c) p_fmi2FreeInstance(c);
    }
}

static void bad_arguments(void) {
    fmi2Component c = inst("args");
    CHECK(c != NULL, "instantiate");
    if (!c) return;
    drive(c, S_STEP);
    fmi2Real v = 0;
    fmi2Integer iv = 0;
    fmi2Boolean bv = 0;
    fmi2String sv = NULL;
    fmi2ValueReference bad = 999999;
#define EXPECT_ERROR_THEN_RESET(expr, what, needle)                                   \
    do {                                                                           \
        clear_log();                                                               \
        CHECK((expr) == fmi2Error, "%s must be fmi2Error", what);                  \
        CHECK(n_errors > 0, "%s: no message", what);                               \
        if (needle) CHECK(strstr(last_error, needle) != NULL, "%s: '%s'", what, last_error); \
        CHECK(p_fmi2DoStep(c, 0.0, 0.01, fmi2True) == fmi2Error, "%s: step after error", what); \
        CHECK(p_fmi2Reset(c) == fmi2OK, "%s: reset", what);                        \
        drive(c, S_STEP);                                                          \
    } while (0)
    const char *none = NULL;
    EXPECT_ERROR_THEN_RESET(p_fmi2GetReal(c, &bad, 1, &v), "GetReal(invalid vr)", "value reference");
    EXPECT_ERROR_THEN_RESET(p_fmi2SetReal(c, &bad, 1, &v), "SetReal(invalid vr)", "value reference");
    EXPECT_ERROR_THEN_RESET(p_fmi2GetInteger(c, &VR_OUT, 1, &iv), "GetInteger(real vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2GetBoolean(c, &VR_OUT, 1, &bv), "GetBoolean(real vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2GetString(c, &VR_OUT, 1, &sv), "GetString(real vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2SetInteger(c, &VR_IN, 1, &iv), "SetInteger(real vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2SetBoolean(c, &VR_IN, 1, &bv), "SetBoolean(real vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2SetString(c, &VR_IN, 1, &sv), "SetString(real vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2GetReal(c, NULL, 1, &v), "GetReal(NULL vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2GetReal(c, &VR_OUT, 1, NULL), "GetReal(NULL value)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2SetReal(c, NULL, 1, &v), "SetReal(NULL vr)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2SetReal(c, &VR_IN, 1, NULL), "SetReal(NULL value)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2SetReal(c, &VR_OUT, 1, &v), "SetReal(output)", none);
    double bads[] = {NAN, INFINITY, -INFINITY};
    for (int i = 0; i < 3; i++) {
        EXPECT_ERROR_THEN_RESET(p_fmi2SetReal(c, &VR_IN, 1, &bads[i]), "SetReal(non-finite)",
                                "non-finite");
        if (VR_PARAM >= 0) {
            fmi2ValueReference vp = (fmi2ValueReference)VR_PARAM;
            EXPECT_ERROR_THEN_RESET(p_fmi2SetReal(c, &vp, 1, &bads[i]),
                                    "SetReal(parameter, non-finite)", "non-finite");
        }
    }
    double steps[] = {0.0, -0.01, NAN, INFINITY, -INFINITY};
    for (int i = 0; i < 5; i++) {
        EXPECT_ERROR_THEN_RESET(p_fmi2DoStep(c, 0.0, steps[i], fmi2True), "DoStep(bad h)",
                                "communicationStepSize");
    }
    EXPECT_ERROR_THEN_RESET(p_fmi2DoStep(c, 7.0, 0.01, fmi2True), "DoStep(wrong point)", none);
    EXPECT_ERROR_THEN_RESET(p_fmi2DoStep(c, NAN, 0.01, fmi2True), "DoStep(NaN point)", none);
    /* FMU states: NULL and garbage */
    clear_log();
    CHECK(p_fmi2GetFMUstate(c, NULL) == fmi2Error, "GetFMUstate(NULL)");
    CHECK(p_fmi2SetFMUstate(c, NULL) == fmi2Error, "SetFMUstate(NULL)");
    fmi2FMUstate nul = NULL;
    CHECK(p_fmi2FreeFMUstate(c, &nul) <= fmi2Warning, "FreeFMUstate(&NULL) is a no-op");
    CHECK(p_fmi2FreeFMUstate(c, NULL) <= fmi2Error, "FreeFMUstate(NULL)");
    CHECK(n_errors >= 2, "NULL FMU state arguments logged");
    CHECK(p_fmi2Reset(c) == fmi2OK, "reset after NULL states");
    drive(c, S_STEP);
    size_t n = 0;
    fmi2FMUstate s = NULL;
    CHECK(p_fmi2GetFMUstate(c, &s) == fmi2OK, "GetFMUstate");
    CHECK(p_fmi2SerializedFMUstateSize(c, s, &n) == fmi2OK && n > 0, "size");
    CHECK(p_fmi2SerializedFMUstateSize(c, s, NULL) == fmi2Error, "size(NULL)");
    fmi2Byte *buf = calloc(n + 16, 1);
    CHECK(p_fmi2SerializeFMUstate(c, s, buf, n - 1) == fmi2Error, "serialize: buffer too small");
    CHECK(p_fmi2SerializeFMUstate(c, s, NULL, n) == fmi2Error, "serialize: NULL buffer");
    CHECK(p_fmi2SerializeFMUstate(c, s, buf, n) == fmi2OK, "serialize");
    fmi2FMUstate s2 = NULL;
    CHECK(p_fmi2DeSerializeFMUstate(c, buf, n, &s2) == fmi2OK && s2, "deserialize");
    CHECK(p_fmi2SetFMUstate(c, s2) == fmi2OK, "set deserialized");
    p_fmi2FreeFMUstate(c, &s2);
    fmi2FMUstate s3 = NULL;
    CHECK(p_fmi2DeSerializeFMUstate(c, buf, n - 1, &s3) == fmi2Error, "deserialize truncated");
    CHECK(p_fmi2DeSerializeFMUstate(c, buf, n + 16, &s3) == fmi2Error, "deserialize too long");
    buf[0] ^= 0x55;
    CHECK(p_fmi2DeSerializeFMUstate(c, buf, n, &s3) == fmi2Error, "deserialize garbage");
    CHECK(p_fmi2DeSerializeFMUstate(c, NULL, n, &s3) == fmi2Error, "deserialize NULL");
    CHECK(p_fmi2DeSerializeFMUstate(c, buf, n, NULL) == fmi2Error, "deserialize to NULL");
    CHECK(s3 == NULL, "no state from garbage");
    free(buf);
    p_fmi2FreeFMUstate(c, &s);
    /* debug logging: unknown category */
    const char *cat[] = {"noSuchCategory"};
    clear_log();
    CHECK(p_fmi2SetDebugLogging(c, fmi2True, 1, cat) == fmi2Error, "unknown category");
    CHECK(p_fmi2SetDebugLogging(c, fmi2True, 1, NULL) == fmi2Error, "NULL categories");
    /* free after an error */
    fmi2Real nan = NAN;
    CHECK(p_fmi2SetReal(c, &VR_IN, 1, &nan) == fmi2Error, "NaN");
    fmi2Real got;
    CHECK(p_fmi2GetReal(c, &VR_OUT, 1, &got) == fmi2OK, "Get in the error state");
    p_fmi2FreeInstance(c);
}

/* ---- many instances in threads ---- */

struct job {
    int id;
    double result;
    int ok;
};

static void *worker(void *arg) {
    struct job *j = arg;
    char name[32];
    snprintf(name, sizeof name, "thread%d", j->id);
    j->ok = 0;
    for (int rep = 0; rep < 3; rep++) {
        fmi2Component c = inst(name);
        if (!c) return NULL;
        if (p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
            p_fmi2EnterInitializationMode(c) != fmi2OK || p_fmi2ExitInitializationMode(c) != fmi2OK)
            return NULL;
        double t = 0.0, v = 0.0;
        for (int k = 0; k < 100; k++) {
            fmi2Real in = 0.01 * (k % 7);
            if (p_fmi2SetReal(c, &VR_IN, 1, &in) != fmi2OK) return NULL;
            if (p_fmi2DoStep(c, t, 0.01, fmi2True) != fmi2OK) return NULL;
            t += 0.01;
            if (p_fmi2GetReal(c, &VR_OUT, 1, &v) != fmi2OK) return NULL;
        }
        /* an error in one instance must not leak into the others */
        if (j->id % 2) {
            fmi2Real nan = NAN;
            if (p_fmi2SetReal(c, &VR_IN, 1, &nan) != fmi2Error) return NULL;
        } else if (p_fmi2Terminate(c) != fmi2OK) {
            return NULL;
        }
        p_fmi2FreeInstance(c);
        j->result = v;
    }
    j->ok = 1;
    return NULL;
}

static void threads(int n) {
    pthread_t th[64];
    struct job jobs[64];
    if (n > 64) n = 64;
    for (int i = 0; i < n; i++) {
        jobs[i].id = i;
        pthread_create(&th[i], NULL, worker, &jobs[i]);
    }
    for (int i = 0; i < n; i++) pthread_join(th[i], NULL);
    for (int i = 0; i < n; i++) {
        CHECK(jobs[i].ok, "thread %d failed", i);
        CHECK(jobs[i].result == jobs[0].result, "thread %d: %.17g vs %.17g", i, jobs[i].result,
              jobs[0].result);
        CHECK(isfinite(jobs[i].result), "thread %d: non-finite output", i);
    }
}

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: %s SO GUID URI VR_IN VR_OUT VR_PARAM|-1 [THREADS]\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
#define LOAD(name)                                                    \
    p_##name = (name##TYPE *)dlsym(lib, #name);                       \
    if (!p_##name) {                                                  \
        fprintf(stderr, "missing export %s\n", #name);                \
        return 2;                                                     \
    }
    LOAD(fmi2GetTypesPlatform) LOAD(fmi2GetVersion) LOAD(fmi2SetDebugLogging)
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate)
    LOAD(fmi2Reset) LOAD(fmi2GetReal) LOAD(fmi2GetInteger) LOAD(fmi2GetBoolean)
    LOAD(fmi2GetString) LOAD(fmi2SetReal) LOAD(fmi2SetInteger) LOAD(fmi2SetBoolean)
    LOAD(fmi2SetString) LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate)
    LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)
    LOAD(fmi2GetDirectionalDerivative) LOAD(fmi2SetRealInputDerivatives)
    LOAD(fmi2GetRealOutputDerivatives) LOAD(fmi2DoStep) LOAD(fmi2CancelStep)
    LOAD(fmi2GetStatus) LOAD(fmi2GetRealStatus) LOAD(fmi2GetIntegerStatus)
    LOAD(fmi2GetBooleanStatus) LOAD(fmi2GetStringStatus)
#undef LOAD
    GUID = argv[2];
    URI = argv[3];
    VR_IN = (fmi2ValueReference)strtoul(argv[4], NULL, 10);
    VR_OUT = (fmi2ValueReference)strtoul(argv[5], NULL, 10);
    VR_PARAM = strtol(argv[6], NULL, 10);
    int n_threads = argc > 7 ? atoi(argv[7]) : 8;

    null_component();
    bad_instantiate();
    state_matrix();
    bad_arguments();
    threads(n_threads);

    printf("misuse driver: %d checks, %d failures\n", checks, failures);
    dlclose(lib);
    return failures ? 1 : 0;
}
