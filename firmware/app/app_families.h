/*
 * firmware/app/app_families.h - the law families of the application, one line each (internal to
 * firmware/app and the ports' scenario reader). A family is its two files, ctl_<family>.{c,h};
 * the header defines its flag APP_LAWS_<FAMILY> (app_laws.h) and its descriptor
 *
 *   #define APP_FAMILY_<FAMILY>(K, CFG, STATE, KEYS)  K(kind, f32, q16) ... CFG(type, member)
 *                                                      STATE(type, member) KEYS(table)
 *
 *   K(kind, f32, q16)    one law per kind, in app_ctl_kind_t's order: app_ctl_<kind> is its kind,
 *                        "<kind>" its name in the scenario files (app_ctl_name), and the family's
 *                        file defines `const app_ctl_vtable_t app_ctl_<kind>_f32` when f32 is 1
 *                        and `app_ctl_<kind>_q16_16` when q16 is 1 (declared here);
 *   CFG(type, member)    the family's configuration block, app_config_t.member (optional);
 *   STATE(type, member)  the family's state block, app_t.cs.member (optional);
 *   KEYS(table)          its scenario section, `const app_key_table_t table` (app_keys.h) that the
 *                        scenario reader walks (optional).
 *
 * From these the application builds, for every family of APP_FAMILIES: the kinds (app.h), the
 * configuration and state blocks of the families the image links (app.h, app_laws.h), the law
 * table and the names (app.c) and the reader's sections (firmware/port/host/ctl_scenario.c). A new
 * family is its two files, one #include and one X(FAMILY) below, and its objects in an image's law
 * list (the Makefile's, for an image that does not link every law).
 */
#ifndef FIRMWARE_APP_APP_FAMILIES_H
#define FIRMWARE_APP_APP_FAMILIES_H

#include "firmware/app/app_defs.h"
#include "firmware/app/app_keys.h"
#include "firmware/app/ctl_base.h"
#include "firmware/app/ctl_clik.h"
#include "firmware/app/ctl_ct_ff.h"
#include "firmware/app/ctl_current.h"
#include "firmware/app/ctl_interaction.h"
#include "firmware/app/ctl_joint_indep.h"
#include "firmware/app/ctl_model_based.h"
#include "firmware/app/ctl_op_space.h"
#include "firmware/app/ctl_vis.h"

/* The families, in the order of their kinds (kind numbers: app_ctl_zero, then these; a new
 * family goes last, so that the kinds before it keep their numbers). */
#define APP_FAMILIES(X) \
    X(JOINT)            \
    X(CT_FF)            \
    X(MODEL_BASED)      \
    X(INTERACTION)      \
    X(BASE)             \
    X(CURRENT)          \
    X(OP_SPACE)         \
    X(CLIK)             \
    X(VIS)

/* Parts a user of a descriptor leaves out. */
#define APP_FAM_NO2_(a, b)
#define APP_FAM_NO3_(a, b, c)
#define APP_FAM_NO1_(a)

/* The laws' interfaces (defined in the family files that the image links). */
#define APP_FAM_DECL_(kind, f32, q16)                                  \
    APP_IF(f32, extern const app_ctl_vtable_t app_ctl_##kind##_f32;)   \
    APP_IF(q16, extern const app_ctl_vtable_t app_ctl_##kind##_q16_16;)
#define APP_FAM_KEYDECL_(table) extern const app_key_table_t table;
#define APP_FAM_DECLS_(F) APP_FAMILY_##F(APP_FAM_DECL_, APP_FAM_NO2_, APP_FAM_NO2_, APP_FAM_KEYDECL_)
APP_FAMILIES(APP_FAM_DECLS_)

/* One kind (the enum of app.h) and one block member of the families the image links. */
#define APP_FAM_KIND_(kind, f32, q16) app_ctl_##kind,
#define APP_FAM_KINDS_(F) APP_FAMILY_##F(APP_FAM_KIND_, APP_FAM_NO2_, APP_FAM_NO2_, APP_FAM_NO1_)
#define APP_FAM_MEMBER_(type, member) type member;
#define APP_FAM_CFG_(F) \
    APP_IF(APP_LAWS_##F, APP_FAMILY_##F(APP_FAM_NO3_, APP_FAM_MEMBER_, APP_FAM_NO2_, APP_FAM_NO1_))
#define APP_FAM_STATE_(F) \
    APP_IF(APP_LAWS_##F, APP_FAMILY_##F(APP_FAM_NO3_, APP_FAM_NO2_, APP_FAM_MEMBER_, APP_FAM_NO1_))

#endif /* FIRMWARE_APP_APP_FAMILIES_H */
