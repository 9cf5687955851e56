/*
 * fltune_controller.h -- fltune C reference runtime of the FL-VB-PSMC controller family.
 *
 * Copied verbatim by `fltune export PARAMS.yaml --format c -o DIR` next to the generated
 * fltune_params.h / fltune_params.c. Compile every .c file in DIR.
 *
 * C99 (also compiles as C++11), no heap, no global state (only the const FLTUNE_PARAMS of
 * fltune_params.c), only <math.h>: cos/cosf, fabs/fabsf, isfinite, NAN, HUGE_VAL. fltune_real is float unless
 * FLTUNE_REAL_DOUBLE is defined (by the generated header when exported with --precision double,
 * or with -DFLTUNE_REAL_DOUBLE on the compiler command line).
 *
 * Algorithm: docs/firmware-integration.md and the discrete-time controller notes (backward Euler,
 * massless proxy, exact implicit solution of the sliding mode; paper eqs. 4-11, 15-17, 32).
 * Units: angles rad, strain m/m, torque N m, time s.
 *
 * Call sequence (every sample period T, e.g. 1 kHz):
 *     fltune_controller c;
 *     fltune_init(&c, &FLTUNE_PARAMS);    once
 *     fltune_reset(&c, theta_encoder);    before enabling the drive (and after any fault recovery)
 *     tau = fltune_step(&c, theta_d, theta_encoder, strain);   each sample -> torque command, N m
 */
#ifndef FLTUNE_CONTROLLER_H
#define FLTUNE_CONTROLLER_H

#include "fltune_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fault bits (same values as fltune.control: FAULT_THETA, FAULT_STRAIN, FAULT_REFERENCE, FAULT_NUMERIC).
 * fltune_fault_now(): this sample; fltune_fault_flags(): latched since the last fltune_reset.
 *   THETA     theta (encoder) NaN/inf: state frozen, torque = gravity compensation at the last valid
 *             angle, clamped to the actuator limit
 *   STRAIN    strain NaN/inf (or the filter output overflowed): the sample runs with v_c = 0, the
 *             band-pass state is not updated
 *   REFERENCE theta_d NaN/inf: the sample runs with the last valid compensated reference
 *   NUMERIC   the new state would not be finite (absurd finite inputs): as THETA
 *   RESET     fltune_reset got a non-finite angle (C only; Python raises InputError): the state is
 *             left as it was; do not enable the drive, retry the reset with a valid angle */
#define FLTUNE_FAULT_THETA 1u
#define FLTUNE_FAULT_STRAIN 2u
#define FLTUNE_FAULT_REFERENCE 4u
#define FLTUNE_FAULT_NUMERIC 8u
#define FLTUNE_FAULT_RESET 16u

/* Controller instance: constants precomputed by fltune_init, the state, the last step's signals.
 * Treat as opaque; read it through the accessors. */
typedef struct fltune_controller {
    const fltune_params *p;
    /* constants (fltune_init) */
    fltune_real T;          /* sample period, s */
    fltune_real HT;         /* H + T, s */
    fltune_real kd_T;       /* K_d/T, N m/rad */
    fltune_real den;        /* K_p + K_i T + K_d/T (filtered derivative: K_d/(T_f + T)), N m/rad */
    fltune_real tfT;        /* T_f + T, s (FLTUNE_DERIVATIVE_FILTER only) */
    fltune_real kpiT;       /* K_p + K_i T, N m/rad */
    fltune_real inv_T;      /* 1/T, 1/s: reciprocals so that the common path does not divide */
    fltune_real inv_HT;     /* 1/(H + T), 1/s */
    fltune_real inv_den;    /* 1/den, rad/(N m) */
    fltune_real inv_tfT;    /* 1/(T_f + T), 1/s (FLTUNE_DERIVATIVE_FILTER only) */
    fltune_real ks_sign;    /* K_s * strain_signal_sign: the sign folded into the gain (BP is linear) */
    fltune_real hot_bound;  /* FLTUNE_FAST_BOUND when the next sample may take the hot path (designed
                               configuration, not the first step, filter states sane), else -1 */
    fltune_real d;          /* filtered derivative term d(k-1), N m (FLTUNE_DERIVATIVE_FILTER only) */
    fltune_real tab_inv_dx; /* deflection table: 1/step, 1/rad (uniform tables) */
    fltune_real tab_umax;   /* deflection table: n - 1 */
    fltune_real tab_ylast;  /* deflection table: last offset, rad */
    fltune_real tab_dy[FLTUNE_DEFLECTION_TABLE_CAPACITY]; /* offset increments per step, rad */
    fltune_real tab_y[FLTUNE_DEFLECTION_TABLE_CAPACITY];  /* active offset row (fltune_set_payload), rad */
    fltune_real defl_coef;  /* active first-order coefficient c, rad */
    /* state */
    fltune_real z[FLTUNE_N_SOS][2]; /* band-pass DF2T states */
    fltune_real theta_p;    /* proxy angle theta_p(k-1), rad */
    fltune_real e;          /* coupling error e(k-1) (pd-sat: err(k-1)), rad */
    fltune_real a;          /* integral of e, a(k-1), rad s */
    fltune_real thd;        /* compensated reference of the previous sample, rad */
    fltune_real theta;      /* last valid measured angle, rad */
    int first;              /* 1 until the first committed step after a reset */
    int fast_ok;            /* filter states small: the fast path may skip the overflow tests */
    int use_filter;         /* K_s != 0 */
    int hot_config;         /* the designed configuration: psmc law, K_s != 0, uniform table */
    unsigned fault;         /* latched FLTUNE_FAULT_* bits */
    unsigned long fault_count; /* faulted samples since fltune_init */
    /* signals of the last step (accessors below; derived ones are computed there) */
    fltune_real s_thp_prev;        /* proxy angle before the step, rad */
    fltune_real s_w;               /* w, sliding (proxy) velocity after the V clamp, rad/s */
    fltune_real s_v_c;             /* K_s BP(strain), rad/s */
    fltune_real s_tau_star;        /* PID coupling torque before the F clamp, N m */
    unsigned s_fault_now;          /* FLTUNE_FAULT_* bits of this sample */
} fltune_controller;

/* Bind the parameter set (kept by pointer: it must outlive the controller), compute the constant
 * combinations, reset at theta = 0 rad. */
void fltune_init(fltune_controller *c, const fltune_params *p);
/* Reset at the measured joint angle theta (rad): proxy = theta, e = a = 0, filter zero, faults
 * cleared; the next step takes no desired-velocity kick. A non-finite theta changes nothing but
 * sets FLTUNE_FAULT_RESET (check fltune_fault_flags() after the reset). */
void fltune_reset(fltune_controller *c, fltune_real theta);
/* Payload the arm carries now (kg): the deflection map switches to it by the design's payload
 * schedule (rows interpolated linearly in mass, clamped at the schedule's ends). Returns 1 when the
 * map changed, 0 (nothing changed) without a schedule or for a non-finite mass. Without a call the
 * nominal map is used; a reset keeps the payload. */
int fltune_set_payload(fltune_controller *c, fltune_real mass_kg);
/* One control sample. theta_d: desired joint angle (rad), theta: measured joint angle (rad),
 * strain: the raw strain reading in the signal's unit (FLTUNE_STRAIN_SIGNAL_UNIT; m/m by default):
 * the runtime subtracts strain_signal_offset and applies strain_signal_sign; strain_gain is K_s in
 * rad/s per signal unit. Returns the joint torque command in N m, always finite and within
 * +-actuator peak torque. Non-finite inputs: see the fault bits above. */
fltune_real fltune_step(fltune_controller *c, fltune_real theta_d, fltune_real theta,
                        fltune_real strain);

/* Accessors: values after the last fltune_step (NaN where the law has no such signal, e.g. the
 * proxy of pd-sat). */
fltune_real fltune_proxy_angle(const fltune_controller *c);       /* theta_p, rad */
fltune_real fltune_proxy_velocity(const fltune_controller *c);    /* rad/s */
fltune_real fltune_sliding_velocity(const fltune_controller *c);  /* w, rad/s */
fltune_real fltune_coupling_error(const fltune_controller *c);    /* e = theta_p - theta, rad */
fltune_real fltune_integral(const fltune_controller *c);          /* a, rad s */
fltune_real fltune_v_c(const fltune_controller *c);               /* rad/s */
fltune_real fltune_theta_d_compensated(const fltune_controller *c); /* rad */
fltune_real fltune_torque_star(const fltune_controller *c);       /* N m */
fltune_real fltune_torque_vb(const fltune_controller *c);         /* N m */
fltune_real fltune_torque_gc(const fltune_controller *c);         /* N m */
fltune_real fltune_torque_unclamped(const fltune_controller *c);  /* N m */
int fltune_saturated(const fltune_controller *c);
int fltune_actuator_saturated(const fltune_controller *c);
unsigned fltune_fault_flags(const fltune_controller *c);          /* latched since reset, 0 = ok */
unsigned fltune_fault_now(const fltune_controller *c);            /* this sample */
unsigned long fltune_fault_count(const fltune_controller *c);

#ifdef __cplusplus
}
#endif

#endif /* FLTUNE_CONTROLLER_H */
