/*
 * firmware/app/app_keys.h - the scenario keys of a law, declared by the law: a const table of
 * key descriptors (plain data: the key, its type and range, where its field is in app_config_t),
 * walked by the port's scenario reader (firmware/port/host/ctl_scenario.c, which holds the
 * keys every law shares: [controller], [controller.jointN], [controller.arm], [trajectory]).
 * A law family with its own section names its `const app_key_table_t` in its descriptor's
 * KEYS(...) (app_families.h; ctl_model_based.h, ctl_interaction.h, ctl_base.h, ctl_current.h).
 * No code; an image that reads no scenario file drops the tables (nothing references them).
 */
#ifndef FIRMWARE_APP_APP_KEYS_H
#define FIRMWARE_APP_APP_KEYS_H

#include <stddef.h>

typedef enum {
    app_key_f32,   /* float: a scenario number (msgs/host/scenario_file.h) within the float range */
    app_key_int,   /* integer (strtol, base 10) in [lo, hi] */
    app_key_sign,  /* integer +1 or -1 */
    app_key_enum,  /* one of names (values[i] for names[i]); names NULL: the controller kinds */
    app_key_ticks  /* seconds, a whole number of APP_TS_S ticks in 1..1000, stored as the count */
} app_key_type_t;

/* One key. The field is at offset in app_config_t (or, port = 1, in the port's own struct),
 * size bytes (integers and enums); a per-joint key's joint 2 field is stride bytes after joint
 * 1's (stride 0: one field); both = 1 sets both joints' fields whatever the section. */
typedef struct {
    const char *group;
    const char *key;
    app_key_type_t type;
    int port;
    size_t offset;
    size_t size;
    size_t stride;
    int both;
    long lo, hi;              /* app_key_int */
    const char *note;         /* app_key_int: said after the range in the error, or NULL */
    const char *const *names; /* app_key_enum: NULL-terminated */
    const long *values;       /* app_key_enum: NULL = the index */
    /* The C name of the field (ctl_scenario_field_t): member, or with stride, member[j]suffix. */
    const char *member;
    const char *suffix;
} app_key_t;

#define APP_KEY_FIELD(member) \
    offsetof(app_config_t, member), sizeof(((app_config_t *)0)->member)
#define APP_KEY_STRIDE(arr) (offsetof(app_config_t, arr[1]) - offsetof(app_config_t, arr[0]))
/* a float in one struct, the servo/encoder/motor/trajectory of a joint, both joints at once */
#define APP_KEY_F(g, k, member) \
    {g, k, app_key_f32, 0, APP_KEY_FIELD(member), 0u, 0, 0, 0, NULL, NULL, NULL, #member, \
     NULL}
#define APP_KEY_FJ(g, k, arr, field) \
    {g, k, app_key_f32, 0, APP_KEY_FIELD(arr[0].field), APP_KEY_STRIDE(arr), 0, 0, 0, NULL, \
     NULL, NULL, #arr, \
     "." #field}
#define APP_KEY_F2(g, k, arr) \
    {g, k, app_key_f32, 0, APP_KEY_FIELD(arr[0]), APP_KEY_STRIDE(arr), 1, 0, 0, NULL, NULL, \
     NULL, #arr, ""}
#define APP_KEY_IJ(g, k, arr, field, lo, hi, note) \
    {g, k, app_key_int, 0, APP_KEY_FIELD(arr[0].field), APP_KEY_STRIDE(arr), 0, lo, hi, note, \
     NULL, NULL, #arr, \
     "." #field}
#define APP_KEY_EJ(g, k, arr, field, names, values) \
    {g, k, app_key_enum, 0, APP_KEY_FIELD(arr[0].field), APP_KEY_STRIDE(arr), 0, 0, 0, NULL, \
     names, values, #arr, \
     "." #field}
#define APP_KEY_E(g, k, member, names, values) \
    {g, k, app_key_enum, 0, APP_KEY_FIELD(member), 0u, 0, 0, 0, NULL, names, values, #member, \
     NULL}

/* One family's keys: the family's flag (app_laws.h, as a string: a program that writes a
 * configuration as C source guards the family's fields with it), its section of the scenario file
 * (each key's group is the section's name), what the reader says is expected for a key not in it,
 * and n rows of keys. APP_KEY_TABLE(FAMILY, section, unknown_key, keys) fills one. */
typedef struct {
    const char *guard;
    const char *section;
    const char *unknown_key;
    const app_key_t *keys;
    size_t n;
} app_key_table_t;
#define APP_KEY_TABLE(family, section, unknown_key, keys) \
    {"APP_LAWS_" #family, section, unknown_key, keys, sizeof(keys) / sizeof((keys)[0])}

#endif /* FIRMWARE_APP_APP_KEYS_H */
