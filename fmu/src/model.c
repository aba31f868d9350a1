/* OpenEV-ThermoSciML plant as an FMI 2.0 co-simulation slave.
 *
 * An independent implementation of the coupled plant at higher fidelity than the Python
 * plant: 8-node cabin (front/rear air, glazing, roof, doors, dashboard, seats, floor),
 * N_LAYERS-layer battery slab plus surface node, reversible heat pump whose capacity is
 * split between cabin and battery with approach-temperature saturation, Thevenin pack and
 * the cabin CO2 balance.  Classic fourth-order Runge-Kutta, n_substeps per communication
 * step.  Every variable lives in one array indexed by its value reference (model_vars.h,
 * generated from openev.fmu.VARIABLES together with modelDescription.xml).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_vars.h"

#define P(name) (inst->v[VR_##name])
#define NC 8                             /* cabin nodes */
#define NS 6                             /* cabin surfaces */
#define NX (1 + N_LAYERS + 1 + NC + 1)   /* soc, layers, surface, cabin nodes, co2 */
#define IX_SOC 0
#define IX_LAYER 1
#define IX_SURF (1 + N_LAYERS)
#define IX_CAB (2 + N_LAYERS)
#define IX_CO2 (2 + N_LAYERS + NC)
#define AIR_FRONT_SHARE 0.55             /* capacity (volume) share of the front air zone */

typedef struct {
    double v[N_VARS];
    double x[NX];
    double time;
    int initialised;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
} Instance;

typedef struct {                         /* the flows of one instant */
    double p_comp, p_blow, p_pump, p_hvac, p_unmet, i, q_gen, q_cab, q_bat, cop, m_fresh;
} Flows;

static void logf_(Instance *inst, fmi2Status st, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if (!inst->cb.logger) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, st, st == fmi2OK ? "log" : "error", "%s", buf);
}

static double sat(double q_req, double q_max) { /* smooth approach-temperature saturation */
    if (q_max <= 0.0) return 0.0;
    return q_max * tanh((q_req > 0.0 ? q_req : 0.0) / q_max);
}

static double r0(const Instance *inst, double t) {
    return P(BATTERY_R0_REF_OHM) * exp(P(BATTERY_R0_EA_J_MOL) / 8.314462618 * (1.0 / t - 1.0 / P(BATTERY_T_REF_K)));
}

static double air_mean(const double *x) {
    return AIR_FRONT_SHARE * x[IX_CAB] + (1.0 - AIR_FRONT_SHARE) * x[IX_CAB + 1];
}

/* flows at state x under the current inputs */
static void flows(const Instance *inst, const double *x, Flows *f) {
    const double u_comp = P(U_COMP), u_blow = P(U_BLOW), u_pump = P(U_PUMP), f_fresh = P(F_FRESH), s = P(S_BATT);
    const double t_amb = P(T_AMB_K);
    const int cooling = t_amb >= P(HEAT_PUMP_T_MODE_SWITCH_K);
    double cop, q_avail, m_blow, t_mix, q_cab_max, q_bat_max, sign, v_oc, r, p_demand, i_lim, p_max, p_load, disc;
    int j;
    if (cooling) {
        cop = P(HEAT_PUMP_COP_COOL_REF) - P(HEAT_PUMP_COP_COOL_SLOPE_PER_K) * (t_amb - P(HEAT_PUMP_T_COP_REF_K));
        if (cop < P(HEAT_PUMP_COP_COOL_MIN)) cop = P(HEAT_PUMP_COP_COOL_MIN);
    } else {
        cop = 1.0 + (P(HEAT_PUMP_COP_HEAT_REF) - 1.0)
                    / (1.0 + exp(-(t_amb - P(HEAT_PUMP_COP_HEAT_T_HALF_K)) / P(HEAT_PUMP_COP_HEAT_WIDTH_K)));
    }
    f->cop = cop;
    f->p_comp = u_comp * (cooling ? P(HEAT_PUMP_P_COMP_MAX_W) : P(HEAT_PUMP_P_HEAT_MAX_W));
    q_avail = cop * f->p_comp;
    m_blow = u_blow * P(HEAT_PUMP_M_BLOW_MAX_KG_S);
    t_mix = f_fresh * t_amb + (1.0 - f_fresh) * air_mean(x);
    q_cab_max = m_blow * P(CABIN_CP_AIR_J_KGK) * (cooling ? t_mix - P(HEAT_PUMP_T_EVAP_MIN_K) : P(HEAT_PUMP_T_COND_MAX_K) - t_mix);
    q_bat_max = u_pump * P(HEAT_PUMP_G_LOOP_MAX_W_K)
                * (cooling ? x[IX_SURF] - P(HEAT_PUMP_T_CHILLER_MIN_K) : P(HEAT_PUMP_T_COOLANT_MAX_K) - x[IX_SURF]);
    sign = cooling ? -1.0 : 1.0;
    f->q_cab = sign * sat((1.0 - s) * q_avail * P(HEAT_PUMP_ETA_CAB), q_cab_max);
    f->q_bat = sign * sat(s * q_avail * P(HEAT_PUMP_ETA_BATT), q_bat_max);
    f->p_blow = P(HEAT_PUMP_P_BLOW_MAX_W) * u_blow * u_blow * u_blow;
    f->p_pump = P(HEAT_PUMP_P_PUMP_MAX_W) * u_pump * u_pump * u_pump;
    f->p_hvac = f->p_comp + f->p_blow + f->p_pump;
    /* pack: series resistance is the mean of the layers' (each layer holds 1/N of every cell) */
    v_oc = P(BATTERY_N_SERIES) * (P(BATTERY_OCV_0_V) + P(BATTERY_OCV_SLOPE_V) * x[IX_SOC]);
    r = 0.0;
    for (j = 0; j < N_LAYERS; j++) r += r0(inst, x[IX_LAYER + j]);
    r /= N_LAYERS;
    p_demand = P(P_TRAC_W) + P(VEHICLE_P_AUX_W) + f->p_hvac;
    i_lim = 0.45 * v_oc / r;
    if (i_lim > P(BATTERY_I_MAX_A)) i_lim = P(BATTERY_I_MAX_A);
    p_max = v_oc * i_lim - r * i_lim * i_lim;
    p_load = p_demand < p_max ? p_demand : p_max;
    f->p_unmet = p_demand - p_load;
    disc = v_oc * v_oc - 4.0 * r * p_load;
    f->i = 2.0 * p_load / (v_oc + sqrt(disc > 0.0 ? disc : 0.0));
    f->q_gen = f->i * f->i * r;
    f->m_fresh = f_fresh * m_blow + P(CABIN_M_INF_KG_S);
}

/* time derivatives of the continuous state */
static void derivatives(const Instance *inst, const double *x, double *dx) {
    Flows f;
    const double t_amb = P(T_AMB_K), cp = P(CABIN_CP_AIR_J_KGK);
    const double g_int = P(REF_G_INT_W_K), ka_l = g_int / 3.0;
    double g_cs, g_c, g_out, g_link, c_layer, q_layer_i2;
    double c[NC], q[NC], g[NC][NC], g_amb[NC], zone[2];
    const double *gf = &P(REF_G_FRONT_GLAZING_W_K); /* front/rear/out/solar, 4 per surface */
    int j, k;
    flows(inst, x, &f);
    /* charge */
    dx[IX_SOC] = -f.i / (3600.0 * P(BATTERY_CAPACITY_AH));
    /* battery slab: layer 0 at the mid-plane, layer N-1 next to the surface node */
    g_cs = P(BATTERY_G_CS_W_K) + P(BATTERY_G_CS_PUMP_W_K) * P(U_PUMP);
    g_c = 1.0 / (1.0 / g_cs - 1.0 / g_int);
    g_out = 1.0 / (1.0 / (2.0 * N_LAYERS * ka_l) + 1.0 / g_c);
    g_link = N_LAYERS * ka_l;
    c_layer = P(BATTERY_C_CORE_J_K) / N_LAYERS;
    q_layer_i2 = f.i * f.i / N_LAYERS;
    for (j = 0; j < N_LAYERS; j++) {
        double t = x[IX_LAYER + j];
        double q_in = q_layer_i2 * r0(inst, t);
        if (j > 0) q_in += g_link * (x[IX_LAYER + j - 1] - t);
        if (j < N_LAYERS - 1) q_in += g_link * (x[IX_LAYER + j + 1] - t);
        else q_in += g_out * (x[IX_SURF] - t);
        dx[IX_LAYER + j] = q_in / c_layer;
    }
    dx[IX_SURF] = (g_out * (x[IX_LAYER + N_LAYERS - 1] - x[IX_SURF]) + f.q_bat + f.p_pump
                   - P(BATTERY_HA_W_K) * (x[IX_SURF] - t_amb)) / P(BATTERY_C_SURF_J_K);
    /* cabin network */
    memset(g, 0, sizeof g);
    for (k = 0; k < NC; k++) c[k] = (&P(REF_C_AIR_FRONT_J_K))[k];
    for (j = 0; j < NS; j++) {
        g[0][2 + j] = g[2 + j][0] = gf[4 * j];
        g[1][2 + j] = g[2 + j][1] = gf[4 * j + 1];
    }
    {
        const double *area = &P(REF_AREA_GLAZING);
        int a, b;
        for (a = 0; a < NS; a++)
            for (b = 0; b < NS; b++)
                if (a != b) g[2 + a][2 + b] = P(REF_H_RAD_W_K) * area[a] * area[b];
    }
    {
        double m_mix = P(REF_M_MIX_BASE_KG_S) + P(REF_M_MIX_BLOW) * P(U_BLOW) * P(HEAT_PUMP_M_BLOW_MAX_KG_S);
        g[0][1] = g[1][0] = m_mix * cp;
    }
    zone[0] = P(REF_SUPPLY_FRONT);
    zone[1] = 1.0 - zone[0];
    g_amb[0] = zone[0] * f.m_fresh * cp + AIR_FRONT_SHARE * P(REF_UA_DIRECT_W_K);
    g_amb[1] = zone[1] * f.m_fresh * cp + (1.0 - AIR_FRONT_SHARE) * P(REF_UA_DIRECT_W_K);
    for (j = 0; j < NS; j++) g_amb[2 + j] = gf[4 * j + 2];
    {
        const double q_sol = P(CABIN_SOLAR_APERTURE_M2) * P(I_SOL_W_M2);
        const double q_occ = P(N_OCC) * P(CABIN_Q_OCC_W);
        const double q_air = f.q_cab + f.p_blow;
        q[0] = zone[0] * q_air + P(REF_OCC_FRONT) * q_occ + AIR_FRONT_SHARE * P(REF_SOLAR_AIR) * q_sol;
        q[1] = zone[1] * q_air + (1.0 - P(REF_OCC_FRONT)) * q_occ + (1.0 - AIR_FRONT_SHARE) * P(REF_SOLAR_AIR) * q_sol;
        for (j = 0; j < NS; j++) q[2 + j] = gf[4 * j + 3] * q_sol;
    }
    for (k = 0; k < NC; k++) {
        double net = q[k] + g_amb[k] * (t_amb - x[IX_CAB + k]);
        int m;
        for (m = 0; m < NC; m++) net += g[k][m] * (x[IX_CAB + m] - x[IX_CAB + k]);
        dx[IX_CAB + k] = net / c[k];
    }
    /* CO2, one well-mixed volume */
    dx[IX_CO2] = (P(N_OCC) * P(AIR_CO2_GEN_M3_S) * 1e6
                  - f.m_fresh / P(CABIN_RHO_AIR_KG_M3) * (x[IX_CO2] - P(AIR_CO2_AMB_PPM))) / P(CABIN_VOLUME_M3);
}

static void rk4(const Instance *inst, double *x, double h) {
    double k1[NX], k2[NX], k3[NX], k4[NX], y[NX];
    int i;
    derivatives(inst, x, k1);
    for (i = 0; i < NX; i++) y[i] = x[i] + 0.5 * h * k1[i];
    derivatives(inst, y, k2);
    for (i = 0; i < NX; i++) y[i] = x[i] + 0.5 * h * k2[i];
    derivatives(inst, y, k3);
    for (i = 0; i < NX; i++) y[i] = x[i] + h * k3[i];
    derivatives(inst, y, k4);
    for (i = 0; i < NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    if (x[IX_SOC] < 0.0) x[IX_SOC] = 0.0;
    if (x[IX_SOC] > 1.0) x[IX_SOC] = 1.0;
}

/* outputs in the two-node vocabulary, plus the flows at the current instant */
static void update_outputs(Instance *inst) {
    Flows f;
    double t_core = 0.0, t_core_max = -1e300, t_trim = 0.0, c_trim = 0.0;
    int j;
    for (j = 0; j < N_LAYERS; j++) {
        t_core += inst->x[IX_LAYER + j] / N_LAYERS;
        if (inst->x[IX_LAYER + j] > t_core_max) t_core_max = inst->x[IX_LAYER + j];
    }
    for (j = 2; j < NC; j++) {
        double cj = (&P(REF_C_AIR_FRONT_J_K))[j];
        t_trim += cj * inst->x[IX_CAB + j];
        c_trim += cj;
    }
    flows(inst, inst->x, &f);
    P(SOC) = inst->x[IX_SOC];
    P(T_CORE_K) = t_core;
    P(T_SURF_K) = inst->x[IX_SURF];
    P(T_AIR_K) = air_mean(inst->x);
    P(T_TRIM_K) = t_trim / c_trim;
    P(CO2_PPM) = inst->x[IX_CO2];
    P(T_AIR_FRONT_K) = inst->x[IX_CAB];
    P(T_AIR_REAR_K) = inst->x[IX_CAB + 1];
    P(T_CORE_MAX_K) = t_core_max;
    P(P_COMP_W) = f.p_comp;
    P(P_BLOW_W) = f.p_blow;
    P(P_PUMP_W) = f.p_pump;
    P(P_HVAC_W) = f.p_hvac;
    P(P_UNMET_W) = f.p_unmet;
    P(I_A) = f.i;
    P(Q_GEN_W) = f.q_gen;
    P(Q_CAB_HVAC_W) = f.q_cab;
    P(Q_BATT_HVAC_W) = f.q_bat;
    P(COP) = f.cop;
}

static void init_state(Instance *inst) {
    int j;
    inst->x[IX_SOC] = P(X0_SOC);
    /* a pack at rest: layers between the initial core and surface temperatures */
    for (j = 0; j < N_LAYERS; j++) inst->x[IX_LAYER + j] = P(X0_T_CORE_K);
    inst->x[IX_SURF] = P(X0_T_SURF_K);
    inst->x[IX_CAB] = inst->x[IX_CAB + 1] = P(X0_T_AIR_K);
    for (j = 2; j < NC; j++) inst->x[IX_CAB + j] = P(X0_T_TRIM_K);
    inst->x[IX_CO2] = P(X0_CO2_PPM);
    inst->initialised = 1;
    update_outputs(inst);
}

/* ------------------------------------------------------------------ FMI 2.0 interface */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)n; (void)cat;
    ((Instance *)c)->logging = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Instance *inst;
    (void)location; (void)visible;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, MODEL_GUID) != 0) {
        if (cb && cb->logger)
            cb->logger(cb->componentEnvironment, name, fmi2Error, "error",
                       "wrong FMU type or GUID (expected %s)", MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    memcpy(inst->v, VAR_START, sizeof inst->v);
    if (cb) inst->cb = *cb;
    strncpy(inst->name, name ? name : "openev", sizeof inst->name - 1);
    inst->logging = logging;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef,
                               fmi2Real tStop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)tStop;
    ((Instance *)c)->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    init_state((Instance *)c);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    memcpy(inst->v, VAR_START, sizeof inst->v);
    inst->initialised = 0;
    inst->time = 0.0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t k;
    if (inst->initialised) update_outputs(inst);
    for (k = 0; k < n; k++) {
        if (vr[k] >= N_VARS) { logf_(inst, fmi2Error, "unknown value reference %u", vr[k]); return fmi2Error; }
        value[k] = inst->v[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t k;
    for (k = 0; k < n; k++) {
        if (vr[k] >= N_VARS) { logf_(inst, fmi2Error, "unknown value reference %u", vr[k]); return fmi2Error; }
        if (!isfinite(value[k])) { logf_(inst, fmi2Error, "non-finite value for reference %u", vr[k]); return fmi2Error; }
        inst->v[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Instance *inst = (Instance *)c;
    int n = (int)P(N_SUBSTEPS), k;
    (void)noSetPrior;
    if (!inst->initialised) { logf_(inst, fmi2Error, "fmi2DoStep before initialisation"); return fmi2Error; }
    if (n < 1) n = 1;
    for (k = 0; k < n; k++) rk4(inst, inst->x, h / n);
    for (k = 0; k < NX; k++)
        if (!isfinite(inst->x[k])) { logf_(inst, fmi2Error, "state %d became non-finite at t = %g", k, t); return fmi2Error; }
    inst->time = t + h;
    return fmi2OK;
}

/* unsupported or trivial parts of the interface */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)c; (void)s; (void)n; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)c; (void)s; (void)b; (void)n; return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)c; (void)b; (void)n; (void)s; return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) { (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { Instance *i = (Instance *)c; if (k == fmi2LastSuccessfulTime) { *v = i->time; return fmi2OK; } return fmi2Error; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Error; }
