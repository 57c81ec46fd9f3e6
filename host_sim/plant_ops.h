/* plant_ops.h - internal: the plant kinds behind plant.c. Not for users of host_sim/plant.h.
 *
 * A kind is one file host_sim/plant_<name>.c that defines one `const plant_ops_t
 * plant_ops_<name>`: its name (the scenario's [plant] kind), its state size and inputs, and the
 * operations below. plant.c looks the kind's table up in its kind table (plant_kinds, index
 * plant_kind_t; plant_ops_of) and keeps what every kind shares: the common parameter checks, the
 * rating, the input checks and the clamp, the finiteness guard, the encoders, the force sensor
 * and the error counters. The tables are const and the operations keep every state in the
 * caller-owned plant_t (nothing allocated, no mutable file-scope state).
 *
 * Adding a kind:
 *   1. one X(<name>) in PLANT_KINDS (host_sim/plant.h), and its input in plant.h's list of kinds;
 *   2. a new file host_sim/plant_<name>.c that defines `const plant_ops_t plant_ops_<name>` (every
 *      member but wire_force_raw is required). Its declaration below and its row in plant.c's
 *      kind table come from PLANT_KINDS (tests/sim/test_plant_kinds.c checks that every kind has
 *      a complete row).
 * Its parameters go into plant_config_t and the scenario reader's field table
 * (host_sim/scenario.c, docs/scenario-format.md); plant_kind_from_name finds it by name.
 */
#ifndef HOST_SIM_PLANT_OPS_H
#define HOST_SIM_PLANT_OPS_H

#include <stddef.h>
#include <stdint.h>

#include "host_sim/plant.h"

/* One kind's properties and operations (the row plant_kinds holds for it). */
typedef struct plant_ops_s plant_ops_t;
struct plant_ops_s {
    const char *name; /* the scenario's [plant] kind, plant_kind_name */
    int nx;           /* plant_t.nx, the state length checked for finiteness, <= PLANT_MAX_NX */
    int n_act;        /* inputs the kind reads, act[0 .. n_act - 1], 1..PLANT_MAX_ACT */
    int n_joints;     /* joints its encoders read and the wire carries, 2..PLANT_MAX_ACT (2 for
                         the kinds of one input: the two-joint messages, joint 2 idle) */
    /* The kind's own parameter checks (plant_config_check has checked the common ones: period,
     * substeps, cmd_limit, rating, encoders, initial joint state, force sensor). 0 or -1. */
    int (*check)(const plant_config_t *cfg);
    /* The input mode the kind accepts under cfg (any other counts in err.bad_input_mode). */
    plant_in_mode_t (*input_mode)(const plant_config_t *cfg);
    /* The rating's largest |u| in the unit of that input, 0 when none is stated. Called on the
     * rated config (motor limits already lowered to the rating). */
    double (*rated_limit)(const plant_config_t *cfg);
    /* Set-up once self->cfg is the checked, rated copy and self->nx is set (self zeroed
     * before): the kind's model state and the integrator (self->rk on self->scratch). 0 or -1. */
    int (*init)(plant_t *self);
    /* The initial state of self->cfg into self->x (zeroed before). */
    void (*reset)(plant_t *self);
    /* One control period on self->x: self->cfg.substeps RK4 steps of h (s) from self->t_s, the
     * input self->u held (plant_rk4_substeps, or the kind's equivalent). */
    void (*advance)(plant_t *self, double h);
    /* The kind's part of plant_sense at the current state: out->truth (t_s and u already set,
     * everything else zeroed), the kind's own counters (wheel_counts), the angles ang the
     * absolute and incremental encoders read (n_joints of them) and the tip force f (N, base
     * frame) the force sensor reads (both zeroed before). Draws no noise. */
    void (*sense)(const plant_t *self, plant_sensors_t *out, double ang[PLANT_MAX_ACT], double f[2]);
    /* The counts the wire's two force_raw channels carry (plant_wire_state saturates them to
     * int16): raw holds sens->force_raw on entry, the kind may replace a channel (the motor's
     * armature current). NULL: the force sensor's counts as they are. May draw noise from
     * self->rng; called once per plant_wire_state. */
    void (*wire_force_raw)(plant_t *self, const plant_sensors_t *sens, int32_t raw[2]);
};

#define PLANT_OPS_DECL_(name) extern const plant_ops_t plant_ops_##name;
PLANT_KINDS(PLANT_OPS_DECL_)
#undef PLANT_OPS_DECL_

/* The operations table of kind; NULL for a value outside plant_kind_t. */
const plant_ops_t *plant_ops_of(plant_kind_t kind);

/* The default advance: self->cfg.substeps steps rk4_step(&self->rk, t_s + k h, h, self->x). */
void plant_rk4_substeps(plant_t *self, double h);

/* The default integrator set-up: self->rk over the first n states of self->x with f (ctx: self)
 * on self->scratch. 0 or -1. */
int plant_rk4_init(plant_t *self, size_t n, rk4_deriv_fn f);

/* The kinematic kinds' shared operations (planar3_kin, scara_kin): the state is the n = n_act
 * joint positions x[0 .. n - 1], the input their velocities, held over the period.
 * plant_kin_input_mode: velocity. plant_kin_rated_limit: 0 (no rating). plant_kin_init: nothing
 * to set up, 0. plant_kin_reset: x = q0_rad. plant_kin_advance: x_j += T u_j, the exact solution
 * of q' = u with u held over the period T = self->cfg.period_s (substeps do not change it). */
int plant_kin_check_lengths(const double *a_m, int n); /* 0 when each a_m[i] is finite, > 0 */
plant_in_mode_t plant_kin_input_mode(const plant_config_t *cfg);
double plant_kin_rated_limit(const plant_config_t *cfg);
int plant_kin_init(plant_t *self);
void plant_kin_reset(plant_t *self);
void plant_kin_advance(plant_t *self, double h);

#endif /* HOST_SIM_PLANT_OPS_H */
