/*
 * firmware/port/mps2_an386/pil_config.h - the controller configuration of the bare-metal image,
 * generated at build time from one scenario file (`make pil-image SCENARIO=scenarios/X.ini`) by
 * pil_gen_config.c, a host program that loads the scenario with the Linux controller's own parser
 * (firmware/port/host/ctl_scenario.h) and writes C source that reproduces what it loaded. The
 * image has no file system; the two ports cannot disagree on a scenario because there is one
 * parser.
 *
 * Why assignments and not a byte image of app_config_t: arm-none-eabi-gcc lays out enums in the
 * smallest integer that holds them (AAPCS "short enums", 1 byte for app_ctl_kind_t), x86-64 gcc
 * in 4 bytes, so the struct layouts differ between the two targets. The generated function starts
 * from app_config_default (the same code on both) and assigns every field of ctl_scenario.c's key
 * table by its C member name, floats as exact hexadecimal literals; the fields no key sets keep
 * the default, as they do in ctl_scenario_load. tests/pil/test_pil_config.c compiles the
 * generated source of every scenario on the host and compares it with ctl_scenario_load_port.
 */
#ifndef FIRMWARE_PORT_MPS2_AN386_PIL_CONFIG_H
#define FIRMWARE_PORT_MPS2_AN386_PIL_CONFIG_H

#include <stdint.h>

#include "firmware/app/app.h"

/* The port's keys of the scenario (ctl_scenario_port_t's), and the run length. */
typedef struct {
    uint32_t watchdog_periods;  /* [controller] watchdog_periods; 0: not set (the port's 3) */
    uint32_t n_periods;         /* round([sim] duration_s / APP_TS_S); 0: run until stopped */
} pil_port_cfg_t;

/* The scenario's configuration: *cfg as ctl_scenario_load_port returns it, *port its port keys.
 * Cannot fail (the generator refused a scenario that does not load). */
void pil_config_get(app_config_t *cfg, pil_port_cfg_t *port);

/* The scenario's name (file name without directory and .ini), for the image's banner. */
extern const char pil_scenario_name[];

/* `pil_gen_config --table OUT.c SCENARIO...` (the host test): one function per scenario that
 * loads, in this table, instead of pil_config_get and pil_scenario_name. */
typedef struct {
    const char *path;
    void (*get)(app_config_t *cfg, pil_port_cfg_t *port);
} pil_config_entry_t;
extern const pil_config_entry_t pil_config_table[];
extern const unsigned pil_config_table_n;

#endif /* FIRMWARE_PORT_MPS2_AN386_PIL_CONFIG_H */
