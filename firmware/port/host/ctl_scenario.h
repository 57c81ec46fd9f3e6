/*
 * firmware/port/host/ctl_scenario.h - reads the controller-owned sections of a scenario INI file
 * into app_config_t (firmware/app/app.h). Host (POSIX) code; uses inih.
 *
 * Sections owned by the controller (docs/scenario-format.md, "Controller sections"):
 *   [controller]            kind, arithmetic, ff_decentralized, joints, watchdog_periods (port)
 *   [controller.joint1|2]   servo gains, transducer constants, encoder decoding, motor data
 *   [controller.arm]        the controller's arm estimate (arm2_params_t) for ct_ff
 *   [trajectory]            defaults for both joints (same keys as [trajectory.jointN])
 *   [trajectory.joint1|2]   kind, q_i_rad, q_f_rad, t0_s, tf_s, qd_c_rad_s
 * Every other section belongs to the plant and is skipped. Within these sections an unknown key
 * or a malformed value is an error. Numbers are the scenario-number grammar of
 * msgs/host/scenario_file.h (C floats, or "pi", "A*pi", "pi/B", "A*pi/B": the manual's 3pi/4 and
 * pi/3 rad/s), the plant's reader's too, stored as float (magnitude <= 3e38). The keys are one
 * const table in ctl_scenario.c; the controller kinds are app_ctl_name's (firmware/app/app.c).
 *
 * The file is read once at start-up; no 1 kHz constraints. Not reentrant-safe across threads only
 * because inih isn't documented so; uses no globals itself.
 */
#ifndef FIRMWARE_PORT_LINUX_CTL_SCENARIO_H
#define FIRMWARE_PORT_LINUX_CTL_SCENARIO_H

#include <stddef.h>

#include "firmware/app/app.h"
#include "msgs/host/scenario_file.h"
#include "msgs/link/link_faults.h"

typedef enum {
    ctl_scenario_ok = 0,
    ctl_scenario_err_open = 1,    /* file cannot be opened/read */
    ctl_scenario_err_syntax = 2,  /* INI syntax error, unknown key or malformed value */
    ctl_scenario_err_config = 3   /* parsed, but app_init rejected the configuration */
} ctl_scenario_status_t;

/* Starts from app_config_default(cfg), applies the controller sections of `path`, then checks the
 * result with app_init on a scratch app_t. On error, err (if not NULL, err_len > 0) receives ONE
 * line without newline, e.g.
 *   "scenarios/p8_5.ini:12: [controller.joint1] kv: expected a number (or A*pi/B), got 'abc'
 *    (not a number)"  (one line; the reason after a number error: msgs/host/scenario_file.h)
 *   "scenarios/p8_5.ini: [trajectory.joint1]: trapezoid infeasible (app_init: traj)"
 *   "scenarios/p8_5.ini:34: expected ']' to close the section header, got '[controller'"
 * and the caller should exit with status 2 after printing it behind its own name
 * ("controller: "). A file that cannot be read: "F: cannot read the scenario file: REASON".
 * Every line of the file is checked for INI syntax (unclosed header, no '=' or ':', longer
 * than 198 characters), the plant's sections too; the FIRST error of the file is the one reported; control characters in echoed text are escaped
 * (\r, \t, \xNN). The line-level rules and messages are those of msgs/host/scenario_file.h, the
 * same reader as the plant's parser. */
ctl_scenario_status_t ctl_scenario_load(const char *path, app_config_t *cfg, char *err,
                                        size_t err_len);

/* Keys of the scenario that configure the port (firmware/port/linux/main.c), not the app, so
 * they are not in app_config_t:
 *   [controller] watchdog_periods = N   1..10000 periods without a fresh state before the
 *                                       watchdog fault (docs/faults.md promise 2); 0 here = the
 *                                       file does not set it (the controller's default is 3;
 *                                       --watchdog-periods overrides the file).
 * Zeroed, then filled, by the _port loaders (even when they fail). */
typedef struct {
    unsigned watchdog_periods;
    double duration_s;    /* [sim] duration_s (the plant's key, read for the default run length;
                             0: not set); --set sim.duration_s=S changes it too */
    link_faults_t faults; /* [faults] (read by both processes; msgs/link/link_faults.h): the
                             controller uses cmd_inject, inject_seed, inject_delay_msgs */
} ctl_scenario_port_t;

/* ctl_scenario_load / ctl_scenario_load_string that also return the port's keys in *port (if
 * not NULL). Same errors and messages. */
ctl_scenario_status_t ctl_scenario_load_port(const char *path, app_config_t *cfg,
                                             ctl_scenario_port_t *port, char *err, size_t err_len);
ctl_scenario_status_t ctl_scenario_load_string_port(const char *text, const char *name,
                                                    app_config_t *cfg, ctl_scenario_port_t *port,
                                                    char *err, size_t err_len);

/* ctl_scenario_load_port / ctl_scenario_load_string_port with overrides: after the file's own
 * lines, each of sets (NULL: none; "SECTION.KEY=VALUE", msgs/host/scenario_file.h) is checked
 * and applied by the same table as a line "KEY = VALUE" of [SECTION] after the file, then the
 * result goes through app_init. Overrides of the plant's sections are skipped, as the file's
 * are (host_sim checks them); an unknown controller/trajectory section or key is an error. An
 * override's error is one line without the file's name, e.g.
 *   "--set controller.joint1.kp=abc: expected a number (or A*pi/B), got 'abc' (not a number)"
 * (a configuration app_init rejects still names the file). */
ctl_scenario_status_t ctl_scenario_load_sets(const char *path, const scenario_sets_t *sets,
                                             app_config_t *cfg, ctl_scenario_port_t *port,
                                             char *err, size_t err_len);
ctl_scenario_status_t ctl_scenario_load_string_sets(const char *text, const char *name,
                                                    const scenario_sets_t *sets,
                                                    app_config_t *cfg, ctl_scenario_port_t *port,
                                                    char *err, size_t err_len);

/* Same, from a NUL-terminated string (tests); `name` is used in the messages. */
ctl_scenario_status_t ctl_scenario_load_string(const char *text, const char *name,
                                               app_config_t *cfg, char *err, size_t err_len);

/* The key table's fields, for a program that reproduces a loaded configuration as C source
 * (firmware/port/mps2_an386/pil_gen_config.c): field i of ctl_scenario_field_count() is at offset
 * (size bytes) in app_config_t, or in ctl_scenario_port_t when port = 1; with a suffix (not NULL)
 * it is one field per joint, n_fields of them (APP_MAX_JOINTS for the joints' arrays, 2 for a
 * law's two-entry array set by one key), joint j's stride * j bytes further and named
 * member[j]suffix, else it is named member (n_fields 1). Several keys may name one field. Integers are read as unsigned of their size
 * unless is_signed. guard: NULL for a field of every image, else the flag (app_laws.h) of the
 * law family that owns it (its block exists only in an image where that flag is 1).
 * ctl_scenario_field_get returns 0, or -1 (i out of range, out NULL). */
typedef struct {
    const char *guard;
    const char *member;
    const char *suffix;
    int port;
    size_t offset, size, stride;
    unsigned n_fields;
    int is_float, is_signed;
} ctl_scenario_field_t;
size_t ctl_scenario_field_count(void);
int ctl_scenario_field_get(size_t i, ctl_scenario_field_t *out);

/* Short name of an app_status_t ("gain", "traj", ...). */
const char *ctl_scenario_app_status_name(app_status_t st);

#endif /* FIRMWARE_PORT_LINUX_CTL_SCENARIO_H */
