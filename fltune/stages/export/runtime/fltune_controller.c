/*
 * fltune_controller.c -- fltune C reference runtime (see fltune_controller.h).
 *
 * Mirrors the Python reference fltune.control (VBPSMC, PDSat) expression by expression, so that the
 * double build reproduces it to rounding (a few ulp): the constant combinations precomputed in
 * fltune_init (reciprocals 1/T, 1/(H+T), 1/den, K_p + K_i T, K_d/T, the uniform table's increments)
 * replace the reference's divisions and groupings. `fltune export --test-vectors` checks it (1e-9
 * relative), and `fltune verify --runtime c` runs it in every scenario.
 * One sample (backward Euler, massless proxy, T sample period, F torque limit, V velocity bound,
 * H time constant):
 *
 *   0a  v_c   = K_s * BP(eps(k))                 band-pass first (DF2T biquads)     (eq. 32)
 *   0b  thd   = theta_d(k) + theta_e(theta_d(k)) deflection compensation             (eq. 15)
 *   1   Psi   = thd - thp + H * ((thd - thd_prev) / T + v_c)                       (eqs. 7, 17)
 *   2   w     = clamp(Psi / (H + T), -V, V)                                        (eqs. 6, 16)
 *   3   e*    = thp + T * w - theta(k)
 *   4   tau*  = Kp*e* + Ki*(a + T*e*) + Kd*(e* - e_prev)/T                          (eqs. 8-10)
 *   5   tau_vb = clamp(tau*, -F, F)                                                  (eqs. 5, 11)
 *   6   e     = e*, or if saturated (tau_vb - Ki*a + (Kd/T)*e_prev) / (Kp + Ki*T + Kd/T)
 *   7   a += T*e ;  thp = theta(k) + e ;  e_prev = e ;  thd_prev = thd
 *   8   tau   = clamp(tau_vb + c_gc*cos(theta(k)), -tau_max, tau_max)
 *
 * The set-valued sgn of the sliding mode is solved exactly by the clamp of step 5 (Kikuuwe et al.,
 * IEEE T-RO 2010): no boundary layer, no chattering.
 *
 * Lean step (~150 instructions in float on x86-64 -O2 including cosf on the designed configuration,
 * see tests/benchmarks/bench_export_c.py): constant combinations precomputed in fltune_init, no
 * division; the libm call comes last so that little is live across it. Three paths give the same
 * numbers: the hot path (the designed configuration -- psmc law, strain feedback, uniform deflection
 * table -- after the first step, inputs finite and below FLTUNE_FAST_BOUND: one comparison against
 * hot_bound decides it, and the tests that cannot fire there fold away; the parameter ranges that
 * guarantee this are validated by `fltune export`), the general path (the first step after a reset,
 * other laws and maps) and the slow path (non-finite or huge inputs: every test of the Python
 * reference). Gravity compensation is not tabulated: it uses the measured theta(k) (discrete
 * controller notes, step 8) while the deflection table is indexed by theta_d(k), so folding cos(theta)
 * into that table would change the law.
 */
#include "fltune_controller.h"

#include <math.h>

#ifdef __FAST_MATH__
#error "fltune_controller.c must not be compiled with -ffast-math: it removes the NaN/inf fault checks"
#endif

#ifdef FLTUNE_REAL_DOUBLE
#define FLTUNE_COS(x) cos(x)
#else
#define FLTUNE_COS(x) cosf(x)
#endif
#define FLTUNE_NAN ((fltune_real)NAN)
#if defined(__GNUC__)
#define FLTUNE_ALWAYS_INLINE __inline__ __attribute__((always_inline))
#else
#define FLTUNE_ALWAYS_INLINE
#endif
#define FLTUNE_ZERO ((fltune_real)0)
/* inputs up to this magnitude (rad, m/m) take the fast path, larger or non-finite ones the checked
 * slow path; results are identical, only the number of tests differs */
#define FLTUNE_FAST_BOUND ((fltune_real)1.0e6)
#define FLTUNE_FAULT_SLOW 0x100u /* internal: slow path, never reported */
#ifdef FLTUNE_REAL_DOUBLE
#define FLTUNE_ABS(x) fabs(x)
#else
#define FLTUNE_ABS(x) fabsf(x)
#endif

/* Increments and last value of the active offset row c->tab_y (fltune_init, fltune_set_payload). */
static void table_prepare(fltune_controller *c)
{
    const int n = c->p->deflection_table_len;
    int i;
    c->tab_ylast = c->tab_y[n > 0 ? n - 1 : 0];
    for (i = 0; i + 1 < n; ++i) {
        c->tab_dy[i] = c->tab_y[i + 1] - c->tab_y[i];
    }
}

int fltune_set_payload(fltune_controller *c, fltune_real mass_kg)
{
    const fltune_params *p = c->p;
    const int np = p->deflection_schedule_len;
    const fltune_real *ms = p->deflection_schedule_payload_kg;
    int i, j;
    if (np < 2 || !isfinite(mass_kg)) {
        return 0;
    }
    if (mass_kg <= ms[0] || mass_kg >= ms[np - 1]) {
        /* clamped at the schedule's ends (Python: interpolate_row) */
        const int r = mass_kg <= ms[0] ? 0 : np - 1;
        for (j = 0; j < p->deflection_table_len; ++j) {
            c->tab_y[j] = p->deflection_schedule_offset_rad[r][j];
        }
        c->defl_coef = p->deflection_schedule_coefficient_rad[r];
    } else {
        fltune_real t;
        i = 0; /* largest i with ms[i] <= m (bisect_right - 1) */
        while (i + 2 < np && ms[i + 1] <= mass_kg) {
            ++i;
        }
        t = (mass_kg - ms[i]) / (ms[i + 1] - ms[i]);
        for (j = 0; j < p->deflection_table_len; ++j) {
            const fltune_real a = p->deflection_schedule_offset_rad[i][j];
            c->tab_y[j] = a + t * (p->deflection_schedule_offset_rad[i + 1][j] - a);
        }
        {
            const fltune_real a = p->deflection_schedule_coefficient_rad[i];
            c->defl_coef = a + t * (p->deflection_schedule_coefficient_rad[i + 1] - a);
        }
    }
    table_prepare(c);
    return 1;
}

void fltune_init(fltune_controller *c, const fltune_params *p)
{
    const fltune_real T = p->sample_period_s;
    c->p = p;
    c->T = T;
    c->HT = p->time_constant_s + T;
    c->kd_T = p->kd_nm_s_per_rad / T;
    c->den = p->kp_nm_per_rad + p->ki_nm_per_rad_s * T + p->kd_nm_s_per_rad / T;
    c->tfT = T;
#ifdef FLTUNE_DERIVATIVE_FILTER
    c->tfT = p->derivative_filter_time_constant_s + T;
    c->den = p->kp_nm_per_rad + p->ki_nm_per_rad_s * T + p->kd_nm_s_per_rad / c->tfT;
#endif
    /* reciprocals: the common path multiplies (a division is 14 cycles on a Cortex-M4F, 1 a multiply) */
    c->kpiT = p->kp_nm_per_rad + p->ki_nm_per_rad_s * T;
    c->inv_T = (fltune_real)1 / T;
    c->inv_HT = (fltune_real)1 / c->HT;
    c->inv_den = (fltune_real)1 / c->den;
    c->inv_tfT = (fltune_real)1 / c->tfT;
    c->ks_sign = p->strain_gain * p->strain_signal_sign;
    c->tab_inv_dx = FLTUNE_ZERO;
    c->tab_umax = (fltune_real)(p->deflection_table_len - 1);
    if (p->deflection_table_len > 1) {
        c->tab_inv_dx = (fltune_real)(p->deflection_table_len - 1) /
                        (p->deflection_table_theta_rad[p->deflection_table_len - 1] -
                         p->deflection_table_theta_rad[0]);
    }
    {
        int i;
        for (i = 0; i < FLTUNE_DEFLECTION_TABLE_CAPACITY; ++i) {
            c->tab_y[i] = p->deflection_table_offset_rad[i];
        }
    }
    c->defl_coef = p->deflection_coefficient_rad;
    table_prepare(c);
    c->use_filter = p->strain_gain != FLTUNE_ZERO;
    c->hot_config = p->law == FLTUNE_LAW_PSMC && c->use_filter &&
                    p->deflection_mode == FLTUNE_DEFLECTION_TABLE && p->deflection_table_uniform &&
                    p->deflection_table_len > 1;
    c->fault_count = 0u;
    c->fault = 0u;
    fltune_reset(c, FLTUNE_ZERO);
}

void fltune_reset(fltune_controller *c, fltune_real theta)
{
    int i;
    const unsigned fault = 0u;
    if (!isfinite(theta)) {
        /* Python raises; here the state stays as it was and the caller sees the flag */
        c->fault |= FLTUNE_FAULT_RESET;
        c->s_fault_now = FLTUNE_FAULT_RESET;
        return;
    }
    for (i = 0; i < FLTUNE_N_SOS; ++i) {
        c->z[i][0] = FLTUNE_ZERO;
        c->z[i][1] = FLTUNE_ZERO;
    }
    c->theta_p = theta;
    c->e = FLTUNE_ZERO;
    c->a = FLTUNE_ZERO;
    c->d = FLTUNE_ZERO;
    c->thd = theta;
    c->theta = theta;
    c->first = 1;
    c->fast_ok = 1;
    c->hot_bound = (fltune_real)-1; /* the first step after a reset takes the general path */
    c->fault = fault;
    c->s_thp_prev = theta;
    c->s_w = FLTUNE_ZERO;
    c->s_v_c = FLTUNE_ZERO;
    c->s_tau_star = FLTUNE_ZERO;
    c->s_fault_now = fault;
}

/* theta_e(theta_d): linear interpolation of the design table, end values held outside it.
 * Uniform grid: index arithmetic. Otherwise: binary search for xs[i] <= x < xs[i+1] (bisect_right)
 * and Python's formula. */
static FLTUNE_ALWAYS_INLINE fltune_real table_offset(const fltune_controller *c, fltune_real x, int hot)
{
    const fltune_params *p = c->p;
    const fltune_real *xs = p->deflection_table_theta_rad;
    const fltune_real *ys = c->tab_y;
    int i;
    if (hot || p->deflection_table_uniform) {
        /* uniform grid: u = (x - x_0)/step, interval floor(u), increments precomputed (fltune_init).
         * x <= x_0 exactly when u <= 0; the upper end is decided on u (continuous there). */
        const fltune_real u = (x - xs[0]) * c->tab_inv_dx;
        if (u <= FLTUNE_ZERO) {
            return ys[0];
        }
        if (u >= c->tab_umax) {
            return c->tab_ylast;
        }
        i = (int)u;
        return ys[i] + (u - (fltune_real)i) * c->tab_dy[i];
    } else {
        const int n = p->deflection_table_len;
        int lo = 0, hi = n - 1; /* invariant xs[lo] <= x < xs[hi] */
        if (x <= xs[0]) {
            return ys[0];
        }
        if (x >= xs[n - 1]) {
            return ys[n - 1];
        }
        while (hi - lo > 1) {
            const int mid = lo + (hi - lo) / 2;
            if (xs[mid] <= x) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        i = lo;
    }
    return ys[i] + (x - xs[i]) * (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i]);
}

static void restore_filter(fltune_controller *c, fltune_real zo[][2])
{
    int i;
    for (i = 0; i < FLTUNE_N_SOS; ++i) {
        c->z[i][0] = zo[i][0];
        c->z[i][1] = zo[i][1];
    }
}

/* THETA / NUMERIC fault: state frozen, gravity compensation at the last valid angle, clamped. */
static fltune_real hold(fltune_controller *c, unsigned now)
{
    const fltune_real tmax = c->p->actuator_peak_torque_nm;
    const fltune_real tgc = c->p->gravity_compensation_nm * FLTUNE_COS(c->theta);
    const fltune_real tau = tgc > tmax ? tmax : (tgc < -tmax ? -tmax : tgc);
    c->fault |= now;
    c->fault_count += 1u;
    c->s_thp_prev = c->theta_p; /* proxy velocity 0 */
    c->s_w = FLTUNE_ZERO;
    c->s_v_c = FLTUNE_ZERO;
    c->s_tau_star = FLTUNE_ZERO;
    c->s_fault_now = now;
    return tau;
}

static fltune_real step_pd_sat(fltune_controller *c, fltune_real theta_d, fltune_real theta,
                               fltune_real cos_theta, unsigned now)
{
    const fltune_params *p = c->p;
    const fltune_real T = c->T;
    const fltune_real F = p->torque_limit_nm;
    const fltune_real tmax = p->actuator_peak_torque_nm;
    const fltune_real thd = (now & FLTUNE_FAULT_REFERENCE) ? (c->first ? c->theta : c->thd) : theta_d;
    const fltune_real err = thd - theta;
    const fltune_real err_prev = c->first ? (thd - c->theta) : c->e;
#ifdef FLTUNE_DERIVATIVE_FILTER
    const fltune_real d = (p->derivative_filter_time_constant_s * c->d +
                           p->kd_nm_s_per_rad * (err - err_prev)) / c->tfT;
    const fltune_real tau_star = p->kp_nm_per_rad * err + d;
    (void)T;
#else
    const fltune_real tau_star = p->kp_nm_per_rad * err + p->kd_nm_s_per_rad * (err - err_prev) / T;
#endif
    const fltune_real tau_pd = tau_star > F ? F : (tau_star < -F ? -F : tau_star);
    const fltune_real tgc = p->gravity_compensation_nm * cos_theta;
    const fltune_real tau_u = tau_pd + tgc;
    const fltune_real tau = tau_u > tmax ? tmax : (tau_u < -tmax ? -tmax : tau_u);
    c->e = err;
#ifdef FLTUNE_DERIVATIVE_FILTER
    c->d = d;
#endif
    c->thd = thd;
    c->theta = theta;
    c->first = 0;
    c->fault |= now;
    if (now != 0u) {
        c->fault_count += 1u;
    }
    c->s_v_c = FLTUNE_ZERO;
    c->s_tau_star = tau_star;
    c->s_fault_now = now;
    return tau;
}

/* The (FL-)VB-PSMC sample. `now` holds the fault bits of the inputs (0 on the fast path, where the
 * compiler drops every fault branch after inlining). `hot` (a constant after inlining) is 1 on the
 * hot path: the designed configuration (strain feedback on, uniform deflection table), not the first
 * step after a reset; the tests those facts decide fold away there. `strain` is the raw reading minus
 * its offset: the signal's sign is folded into the gain (ks_sign; the band-pass is linear and
 * negation is exact). */
static FLTUNE_ALWAYS_INLINE fltune_real step_psmc(fltune_controller *c, fltune_real theta_d,
                                                  fltune_real theta, fltune_real strain,
                                                  unsigned now, int hot)
{
    const fltune_params *p = c->p;
    const fltune_real T = c->T;
    const fltune_real a = c->a;
    const fltune_real V = p->velocity_limit_rad_s;
    const fltune_real F = p->torque_limit_nm;
    fltune_real zo[FLTUNE_N_SOS][2] = {{0}}; /* old filter state, restored if not committed */
    fltune_real v_c = FLTUNE_ZERO;
    fltune_real thd, thp, e_prev, thd_prev, psi, w, e_star, tau_star, tau_vb, e, a_new, thp_new;
    fltune_real tau_u, tmax;
    int filtered = 0;
    int i;

    /* 0a. strain feedback: filter first; the new filter state is committed with the step */
    if ((hot || c->use_filter) && !(now & FLTUNE_FAULT_STRAIN)) {
        fltune_real x = strain;
        for (i = 0; i < FLTUNE_N_SOS; ++i) {
            const fltune_real *s = p->sos_cmsis[i]; /* {b0, b1, b2, -a1, -a2} */
            const fltune_real y = s[0] * x + c->z[i][0];
            zo[i][0] = c->z[i][0];
            zo[i][1] = c->z[i][1];
            c->z[i][0] = s[1] * x + s[3] * y + c->z[i][1];
            c->z[i][1] = s[2] * x + s[4] * y;
            x = y;
        }
        v_c = c->ks_sign * x;
        filtered = 1;
        /* fast path: |strain| <= FLTUNE_FAST_BOUND, filter states sane (fast_ok), |K_s| <= 1e6 and a
         * stable filter cannot overflow, so the test folds away there */
        if (now != 0u && !(v_c - v_c == FLTUNE_ZERO)) { /* not finite: x - x is 0 only if finite */
            now |= FLTUNE_FAULT_STRAIN;
            v_c = FLTUNE_ZERO;
            restore_filter(c, zo);
            filtered = 0;
        }
    }
    /* 0b. deflection-compensated reference (eq. 15); a bad reference holds the last valid one */
    if (now & FLTUNE_FAULT_REFERENCE) {
        thd = c->first ? c->theta_p : c->thd;
    } else {
        if (hot || p->deflection_mode == FLTUNE_DEFLECTION_TABLE) {
            thd = theta_d + table_offset(c, theta_d, hot);
        } else if (p->deflection_mode == FLTUNE_DEFLECTION_FIRST_ORDER) {
            thd = theta_d + c->defl_coef * FLTUNE_COS(theta_d);
        } else {
            thd = theta_d;
        }
        /* on the fast path |theta_d| <= FLTUNE_FAST_BOUND and the offsets are validated finite
         * (|theta_e| <= pi), so thd is finite and the test folds away */
        if (now != 0u && !(thd - thd == FLTUNE_ZERO)) { /* not finite */
            now |= FLTUNE_FAULT_REFERENCE;
            thd = c->first ? c->theta_p : c->thd;
        }
    }
    thp = c->theta_p;
    e_prev = c->e;
    if (!hot && c->first) {
        thd_prev = thd; /* no desired-velocity kick after a reset */
        if (p->proxy_start_reference) {
            thp = thd;
            e_prev = thd - c->theta;
        }
    } else {
        thd_prev = c->thd;
    }
    /* 1-2. proxy velocity on the velocity-bounded sliding manifold */
    psi = thd - thp + p->time_constant_s * ((thd - thd_prev) * c->inv_T + v_c);
    w = psi * c->inv_HT;
    if (w > V) {
        w = V;
    } else if (w < -V) {
        w = -V;
    }
    /* 3-4. candidate coupling error and PID coupling torque */
    e_star = thp + T * w - theta;
#ifdef FLTUNE_DERIVATIVE_FILTER
    /* filtered derivative d_k = (T_f d_(k-1) + K_d (e_k - e_(k-1))) / (T_f + T), linear in e_k */
    tau_star = p->kp_nm_per_rad * e_star + p->ki_nm_per_rad_s * (a + T * e_star) +
               (p->derivative_filter_time_constant_s * c->d + p->kd_nm_s_per_rad * (e_star - e_prev)) *
                   c->inv_tfT;
#define FLTUNE_PULL_BACK(tv) ((tv) - p->ki_nm_per_rad_s * a - \
    (p->derivative_filter_time_constant_s * c->d - p->kd_nm_s_per_rad * e_prev) * c->inv_tfT) * c->inv_den
#else
    /* K_p e* + K_i (a + T e*) + (K_d/T)(e* - e(k-1)), grouped as (K_p + K_i T) e* + K_i a + ... */
    tau_star = c->kpiT * e_star + p->ki_nm_per_rad_s * a + c->kd_T * (e_star - e_prev);
#define FLTUNE_PULL_BACK(tv) ((tv) - p->ki_nm_per_rad_s * a + c->kd_T * e_prev) * c->inv_den
#endif
    /* 5-6. torque limit F; on saturation pull the proxy back so the coupling torque is +-F */
    if (tau_star > F) {
        tau_vb = F;
        e = FLTUNE_PULL_BACK(tau_vb);
    } else if (tau_star < -F) {
        tau_vb = -F;
        e = FLTUNE_PULL_BACK(tau_vb);
    } else {
        tau_vb = tau_star;
        e = e_star;
    }
#undef FLTUNE_PULL_BACK
    /* 7. new state */
    a_new = a + T * e;
    thp_new = theta + e;
    {
        /* Python tests a_new + thp_new + tau_u + psi + tau_star; tau_u = tau_vb + tau_gc with
         * |tau_gc| <= |c_g| finite, so testing tau_vb decides the same except within |c_g| of the
         * overflow threshold, and lets the libm call below come last. On the hot path |theta| <=
         * 1e6 makes thp_new = theta + e finite exactly when e is (an ulp of a float near its maximum
         * is 2e31), and e is finite when a_new = a + T e and tau_star are (tau_star is not finite when
         * e* is not); tau_vb = tau_star or +-F: those two terms decide nothing there. */
        const fltune_real sum = hot ? a_new + psi + tau_star : a_new + thp_new + tau_vb + psi + tau_star;
        if (!(sum - sum == FLTUNE_ZERO)) { /* the new state would not be finite */
            if (filtered) {
                restore_filter(c, zo);
            }
            return hold(c, (now & ~FLTUNE_FAULT_SLOW) | FLTUNE_FAULT_NUMERIC);
        }
    }
    /* commit (the filter state is already updated) */
#ifdef FLTUNE_DERIVATIVE_FILTER
    c->d = (p->derivative_filter_time_constant_s * c->d + p->kd_nm_s_per_rad * (e - e_prev)) * c->inv_tfT;
#endif
    c->theta_p = thp_new;
    c->e = e;
    c->a = a_new;
    c->thd = thd;
    c->theta = theta;
    if (!hot) {
        c->first = 0;
    }
    now &= ~FLTUNE_FAULT_SLOW;
    if (now != 0u) {
        c->fault |= now;
        c->fault_count += 1u;
    }
    c->s_thp_prev = thp;
    c->s_w = w;
    c->s_v_c = v_c;
    c->s_tau_star = tau_star;
    c->s_fault_now = now;
    /* 8. rigid gravity compensation on the measured angle, actuator clamp */
    tau_u = tau_vb + p->gravity_compensation_nm * FLTUNE_COS(theta);
    tmax = c->p->actuator_peak_torque_nm;
    return tau_u > tmax ? tmax : (tau_u < -tmax ? -tmax : tau_u);
}

/* Slow path: an input is non-finite or huge. Same algorithm with every check of the Python
 * reference; huge finite inputs that are otherwise valid come here with now = 0 and the fault bit
 * FLTUNE_FAULT_SLOW (internal, stripped) forcing the full checks. */
static fltune_real step_faulted(fltune_controller *c, fltune_real theta_d, fltune_real theta,
                                fltune_real strain)
{
    const unsigned now = (isfinite(theta) ? 0u : FLTUNE_FAULT_THETA) |
                         (isfinite(strain) ? 0u : FLTUNE_FAULT_STRAIN) |
                         (isfinite(theta_d) ? 0u : FLTUNE_FAULT_REFERENCE);
    if (now & FLTUNE_FAULT_THETA) {
        return hold(c, now);
    }
    if (c->p->law == FLTUNE_LAW_PD_SAT) {
        return step_pd_sat(c, theta_d, theta, FLTUNE_COS(theta), now);
    }
    {
        const fltune_real tau = step_psmc(c, theta_d, theta, strain, now | FLTUNE_FAULT_SLOW, 0);
        int i, ok = 1;
        for (i = 0; i < FLTUNE_N_SOS; ++i) {
            ok &= FLTUNE_ABS(c->z[i][0]) <= FLTUNE_FAST_BOUND && FLTUNE_ABS(c->z[i][1]) <= FLTUNE_FAST_BOUND;
        }
        c->fast_ok = ok;
        return tau;
    }
}

/* May the next sample take the hot path? The designed configuration ((FL-)VB-PSMC law, strain
 * feedback on, uniform deflection table), after the first step, with sane filter states. */
static void update_hot(fltune_controller *c)
{
    c->hot_bound = c->hot_config && c->fast_ok && !c->first ? FLTUNE_FAST_BOUND : (fltune_real)-1;
}

/* Every sample that is not hot: the first after a reset, other configurations (pd-sat, no strain
 * feedback, first-order or non-uniform deflection maps), and non-finite or huge inputs. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static fltune_real step_general(fltune_controller *c, fltune_real theta_d, fltune_real theta,
                                fltune_real strain)
{
    fltune_real tau;
    /* fast: every input finite and of sane size (a NaN or inf makes the sum NaN/inf, which fails the
     * comparison), filter states sane */
    if (!(FLTUNE_ABS(theta_d) + FLTUNE_ABS(theta) + FLTUNE_ABS(strain) <= FLTUNE_FAST_BOUND &&
          c->fast_ok)) {
        tau = step_faulted(c, theta_d, theta, strain);
    } else if (c->p->law == FLTUNE_LAW_PD_SAT) {
        tau = step_pd_sat(c, theta_d, theta, FLTUNE_COS(theta), 0u);
    } else {
        tau = step_psmc(c, theta_d, theta, strain, 0u, 0);
    }
    update_hot(c);
    return tau;
}

fltune_real fltune_step(fltune_controller *c, fltune_real theta_d, fltune_real theta,
                        fltune_real raw)
{
    /* the raw reading in the signal's unit, offset removed (the sign is in ks_sign; x - 0 == x
     * exactly, so the default unit strain runs on the reading itself) */
    const fltune_real strain = raw - c->p->strain_signal_offset;
    /* hot path: inputs finite and below FLTUNE_FAST_BOUND, and hot_bound says the configuration
     * and the state allow it (hot_bound = -1 sends everything to the general path) */
    if (FLTUNE_ABS(theta_d) + FLTUNE_ABS(theta) + FLTUNE_ABS(strain) <= c->hot_bound) {
        return step_psmc(c, theta_d, theta, strain, 0u, 1);
    }
    return step_general(c, theta_d, theta, strain);
}

#define FLTUNE_IS_PD(c) ((c)->p->law == FLTUNE_LAW_PD_SAT)

fltune_real fltune_proxy_angle(const fltune_controller *c)
{
    return FLTUNE_IS_PD(c) ? FLTUNE_NAN : c->theta_p;
}
fltune_real fltune_proxy_velocity(const fltune_controller *c)
{
    return FLTUNE_IS_PD(c) ? FLTUNE_NAN : (c->theta_p - c->s_thp_prev) / c->T;
}
fltune_real fltune_sliding_velocity(const fltune_controller *c)
{
    return FLTUNE_IS_PD(c) ? FLTUNE_NAN : c->s_w;
}
fltune_real fltune_coupling_error(const fltune_controller *c)
{
    return FLTUNE_IS_PD(c) ? FLTUNE_NAN : c->e;
}
fltune_real fltune_integral(const fltune_controller *c)
{
    return FLTUNE_IS_PD(c) ? FLTUNE_NAN : c->a;
}
fltune_real fltune_v_c(const fltune_controller *c) { return c->s_v_c; }
fltune_real fltune_theta_d_compensated(const fltune_controller *c)
{
    return c->first ? FLTUNE_NAN : c->thd;
}
fltune_real fltune_torque_star(const fltune_controller *c) { return c->s_tau_star; }
fltune_real fltune_torque_vb(const fltune_controller *c)
{
    const fltune_real F = c->p->torque_limit_nm;
    const fltune_real t = c->s_tau_star;
    return t > F ? F : (t < -F ? -F : t);
}
fltune_real fltune_torque_gc(const fltune_controller *c)
{
    return c->p->gravity_compensation_nm * FLTUNE_COS(c->theta);
}
fltune_real fltune_torque_unclamped(const fltune_controller *c)
{
    return fltune_torque_vb(c) + fltune_torque_gc(c);
}
int fltune_saturated(const fltune_controller *c) { return fltune_torque_vb(c) != c->s_tau_star; }
int fltune_actuator_saturated(const fltune_controller *c)
{
    const fltune_real tmax = c->p->actuator_peak_torque_nm;
    const fltune_real t = fltune_torque_unclamped(c);
    return (t > tmax ? tmax : (t < -tmax ? -tmax : t)) != t;
}
unsigned fltune_fault_flags(const fltune_controller *c) { return c->fault; }
unsigned fltune_fault_now(const fltune_controller *c) { return c->s_fault_now; }
unsigned long fltune_fault_count(const fltune_controller *c) { return c->fault_count; }
