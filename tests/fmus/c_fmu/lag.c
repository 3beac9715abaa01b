/* A first-order actuator lag as a hand-written FMI 2.0 co-simulation FMU (a "third-party" FMU
 * for the tests: none of rotorcosim's code is in it).
 *
 *   tau y' = u - y,  y(0) = y0
 *
 * integrated exactly over each step for u held (zero-order hold):
 *   y(t + h) = u + (y(t) - u) exp(-h / tau).
 *
 * Value references (modelDescription.xml beside this file):
 *   0 u [N] input, 1 y [N] output, 2 tau [s] parameter, 3 y0 [N] parameter,
 *   4 fail_at [s] parameter: fmi2DoStep returns fmi2Error for a step that starts at or after it
 *     (to test how a master reports a failing FMU).
 * The FMU state can be got and set (a copy of the instance), but not serialized.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f003}"
#define N_REALS 5

typedef struct {
    fmi2Real r[N_REALS];
    fmi2Real time;
} State;

typedef struct {
    State s;
    fmi2CallbackFunctions cb;
    char name[128];
} Instance;

static void say(Instance *inst, fmi2Status status, const char *category, const char *message)
{
    if (inst->cb.logger)
        inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, "%s", message);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    snprintf(tmp.name, sizeof tmp.name, "%s", instanceName ? instanceName : "lag");
    if (fmuType != fmi2CoSimulation) {
        say(&tmp, fmi2Error, "logStatusError", "lag is a co-simulation FMU only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, GUID) != 0) {
        char msg[256];
        snprintf(msg, sizeof msg, "GUID mismatch: the binary is " GUID " but the caller gave %s",
                 fmuGUID ? fmuGUID : "(null)");
        say(&tmp, fmi2Error, "logStatusError", msg);
        return NULL;
    }
    Instance *inst = calloc(1, sizeof(Instance));
    *inst = tmp;
    inst->s.r[2] = 0.1;       /* tau */
    inst->s.r[4] = INFINITY;  /* fail_at */
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{
    ((Instance *)c)->s.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = c;
    if (!(inst->s.r[2] > 0)) {
        say(inst, fmi2Error, "logStatusError", "tau must be positive");
        return fmi2Error;
    }
    inst->s.r[1] = inst->s.r[3];   /* y = y0 */
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *inst = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_REALS) return fmi2Error;
        value[i] = inst->s.r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *inst = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_REALS || vr[i] == 1) return fmi2Error;
        inst->s.r[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Instance *inst = c;
    fmi2Real *r = inst->s.r;
    if (t >= r[4]) {
        char msg[128];
        snprintf(msg, sizeof msg, "actuator failure at t = %g s (fail_at = %g s)", t, r[4]);
        say(inst, fmi2Error, "logStatusError", msg);
        return fmi2Error;
    }
    r[1] = r[0] + (r[1] - r[0]) * exp(-h / r[2]);
    inst->s.time = t + h;
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    State *copy = *state ? (State *)*state : malloc(sizeof(State));
    *copy = ((Instance *)c)->s;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    ((Instance *)c)->s = *(State *)state;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    free(*state);
    *state = NULL;
    return fmi2OK;
}

/* Not supported (canSerializeFMUstate="false", no integers, booleans, strings, derivatives). */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v)
{
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Instance *)c)->s.time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Discard; }
