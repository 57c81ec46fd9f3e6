/*
 * firmware/app/app_laws.h - the law list of one image: which law families (and which arithmetic)
 * are linked, chosen at compile time by one define of the image (internal to firmware/app and
 * the ports that own an app_t).
 *
 *   (no define)        every law, float and Q16.16: the host programs, the tests, the full
 *                      bare-metal image
 *   APP_LAWS_JOINT_Q   the Q16.16 joint laws only (Problems 8.4-8.7): `make pil-size`'s
 *                      build/pil/size-joint-q.elf; no float sensing and no float servo state
 *
 * Each APP_LAWS_<FAMILY> is 0 or 1. app_t (app.h) holds the state block of a family only when it
 * is 1, and the dispatcher's table (app.c) has its rows only then: app_init refuses a kind whose
 * family is not in the image with app_err_kind, and a kind linked without the requested
 * arithmetic with app_err_arith. An image links the law files of its families (the Makefile's
 * list for the joint image); nothing else names the laws left out, so there is no stub to write.
 * Every translation unit of one image must see the same define (app_t's layout depends on it).
 */
#ifndef FIRMWARE_APP_APP_LAWS_H
#define FIRMWARE_APP_APP_LAWS_H

#if defined(APP_LAWS_JOINT_Q)
#define APP_LAWS_F32 0           /* any float law (and the float sensing, float servo state) */
#define APP_LAWS_Q16_16 1        /* any Q16.16 law (and the Q16.16 sensing) */
#define APP_LAWS_JOINT 1         /* ctl_joint_indep.c, ctl_joint_indep_q.c: 8.4-8.7 */
#define APP_LAWS_CT_FF 0         /* ctl_ct_ff.c: 8.11 */
#define APP_LAWS_MODEL_BASED 0   /* ctl_model_based.c: 8.10, 8.12-8.14 */
#define APP_LAWS_INTERACTION 0   /* ctl_interaction.c: 9.3, 9.10 */
#define APP_LAWS_BASE 0          /* ctl_base.c: 11.16, 11.18 */
#define APP_LAWS_CURRENT 0       /* ctl_current.c: 5.3 */
#else
#define APP_LAWS_F32 1
#define APP_LAWS_Q16_16 1
#define APP_LAWS_JOINT 1
#define APP_LAWS_CT_FF 1
#define APP_LAWS_MODEL_BASED 1
#define APP_LAWS_INTERACTION 1
#define APP_LAWS_BASE 1
#define APP_LAWS_CURRENT 1
#endif

/* Shared blocks (ctl_common.h): the joint servo state (PI, acceleration filter) of the joint
 * laws and of the 8.11 servo; the controller's arm model of 8.11, 8.10-8.14 and 9.3/9.10. */
#define APP_LAWS_SERVO (APP_LAWS_JOINT || APP_LAWS_CT_FF)
#define APP_LAWS_ARM (APP_LAWS_CT_FF || APP_LAWS_MODEL_BASED || APP_LAWS_INTERACTION)

#if !APP_LAWS_F32 && (APP_LAWS_MODEL_BASED || APP_LAWS_INTERACTION || APP_LAWS_BASE || \
                      APP_LAWS_CURRENT)
#error "app_laws.h: the float-only law families need APP_LAWS_F32"
#endif
#if !APP_LAWS_F32 && !APP_LAWS_Q16_16
#error "app_laws.h: an image needs one arithmetic"
#endif

#endif /* FIRMWARE_APP_APP_LAWS_H */
