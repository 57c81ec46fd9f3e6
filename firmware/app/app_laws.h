/*
 * firmware/app/app_laws.h - the law list of one image: which law families (and which arithmetic)
 * are linked, chosen at compile time by one define of the image (internal to firmware/app and
 * the ports that own an app_t).
 *
 *   (no define)        every law, float and Q16.16: the host programs, the tests, the full
 *                      bare-metal image
 *   APP_LAWS_JOINT_Q   the Q16.16 joint laws only (Problems 8.4-8.7): `make pil-size`'s
 *                      build/pil/size-joint-q.elf; no float sensing and no float servo state;
 *                      two joints at most (APP_MAX_JOINTS_IMAGE: the arrays of app_t for two)
 *
 * Each family's flag APP_LAWS_<FAMILY> is 0 or 1: an image define sets the flags of the families
 * it links and APP_LAWS_ALL 0; every flag it leaves out takes APP_LAWS_ALL (the family's header,
 * ctl_<family>.h). app_t (app.h) holds the configuration and state blocks of a family only when
 * its flag is 1, and the dispatcher's table (app.c) has its rows only then: app_init refuses a
 * kind whose family is not in the image with app_err_kind, and a kind linked without the requested
 * arithmetic with app_err_arith. An image links the law files of its families (the Makefile's
 * list for the joint image); nothing else names the laws left out, so there is no stub to write.
 * Every translation unit of one image must see the same define (app_t's layout depends on it).
 * The family list itself is app_families.h.
 */
#ifndef FIRMWARE_APP_APP_LAWS_H
#define FIRMWARE_APP_APP_LAWS_H

#if defined(APP_LAWS_JOINT_Q)
#define APP_LAWS_ALL 0       /* the families not named here are left out */
#define APP_LAWS_F32 0       /* any float law (and the float sensing, float servo state) */
#define APP_LAWS_Q16_16 1    /* any Q16.16 law (and the Q16.16 sensing) */
#define APP_LAWS_JOINT 1     /* ctl_joint_indep.c, ctl_joint_indep_q.c: 8.4-8.7 */
#define APP_LAWS_SERVO 1     /* the shared joint servo block (ctl_common.h) */
#define APP_LAWS_ARM 0       /* the shared arm model block (ctl_common.h) */
#define APP_LAWS_TRAJ_POINTS 0 /* joint references beyond hold, step, trapezoid (app.h) */
#define APP_MAX_JOINTS_IMAGE 2 /* the joint laws drive two joints: app_t's arrays of two */
#else
#define APP_LAWS_ALL 1
#define APP_LAWS_F32 1
#define APP_LAWS_Q16_16 1
#define APP_LAWS_SERVO 1
#define APP_LAWS_ARM 1
#define APP_LAWS_TRAJ_POINTS 1
#endif

#if !APP_LAWS_F32 && !APP_LAWS_Q16_16
#error "app_laws.h: an image needs one arithmetic"
#endif

/* Compile-time selection used by the family list (app_families.h): APP_IF(c, x...) is x when c
 * expands to 1 and nothing when it expands to 0; APP_VT(has, img, vt) is &vt when a law has the
 * twin (has) and the image links that arithmetic (img), else NULL. */
#define APP_IF(c, ...) APP_IF_(c, __VA_ARGS__)
#define APP_IF_(c, ...) APP_IF_##c(__VA_ARGS__)
#define APP_IF_1(...) __VA_ARGS__
#define APP_IF_0(...)
#define APP_VT(has, img, vt) APP_VT_(has, img, vt)
#define APP_VT_(has, img, vt) APP_VT_##has##img(vt)
#define APP_VT_11(vt) (&(vt))
#define APP_VT_10(vt) NULL
#define APP_VT_01(vt) NULL
#define APP_VT_00(vt) NULL

#endif /* FIRMWARE_APP_APP_LAWS_H */
