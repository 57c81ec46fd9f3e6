/* firmware/port/mps2_an386/laws_absent.c - for the image with only the joint laws (`make
 * pil-size`: build/pil/size-joint-q.elf): the controller table entries of the laws left out of
 * that image (ctl_ct_ff.c, ctl_model_based.c, ctl_interaction.c, ctl_base.c, ctl_current.c), each
 * an init that rejects the kind (app_err_kind), so app.c's table links without their code. */
#include <stddef.h>

#include "firmware/app/app_ctl.h"

static app_status_t absent_init(app_t *self)
{
    (void)self;
    return app_err_kind;
}

#define ABSENT {absent_init, NULL, NULL}
const app_ctl_vtable_t app_ctl_ct_ff_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_ct_ff_q16_16 = ABSENT;
const app_ctl_vtable_t app_ctl_pd_gravity_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_inverse_dynamics_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_robust_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_adaptive_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_impedance_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_hybrid_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_base_posture_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_base_cartesian_f32 = ABSENT;
const app_ctl_vtable_t app_ctl_current_pi_f32 = ABSENT;
