/*
 * firmware/port/mps2_an386/pil_gen_config.c - build/pil/bin/pil_gen_config, a HOST program: the
 * controller configuration of a scenario as C source for the bare-metal image (pil_config.h says
 * why assignments).
 *
 *   pil_gen_config SCENARIO OUT.c           pil_config_get and pil_scenario_name of SCENARIO
 *   pil_gen_config --table OUT.c SCENARIO... one function per scenario that loads, in
 *                                           pil_config_table (tests/pil/test_pil_config.c); the
 *                                           others are named on stderr and left out
 *
 * The scenario is loaded by ctl_scenario_load_port (the Linux controller's parser); every field of
 * its key table (ctl_scenario_field_get) is written as an assignment to the named member. The run
 * length is [sim] duration_s in the shared number grammar (msgs/host/scenario_file.h), as the
 * Linux controller reads its default run length.
 *
 * Exit status: 0 written; 1 OUT.c not written; 2 usage, or SCENARIO does not load (one line).
 */
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/port/host/ctl_scenario.h"
#include "firmware/port/mps2_an386/pil_config.h"
#include "msgs/host/scenario_file.h"

#define PROG "pil_gen_config"

/* [sim] duration_s, the Linux controller's default run length (main.c reads it the same way). */
static int dur_handler(void *user, const char *section, const char *name, const char *value)
{
    double v;
    if (strcmp(section, "sim") == 0 && strcmp(name, "duration_s") == 0 &&
        scenario_number_parse(value, &v) == scenario_number_ok && v >= 0.0) {
        *(double *)user = v;
    }
    return 1;
}

/* One field's value as a C literal: floats in exact hexadecimal, integers in decimal. */
static void literal(const ctl_scenario_field_t *f, const unsigned char *p, char *buf, size_t n)
{
    if (f->is_float) {
        float x;
        memcpy(&x, p, sizeof x);
        (void)snprintf(buf, n, "%af", (double)x);
        return;
    }
    unsigned long u = 0u;
    for (size_t b = 0u; b < f->size; ++b) { /* little endian on the host (x86-64) */
        u |= (unsigned long)p[b] << (8u * b);
    }
    if (f->is_signed && f->size < sizeof u && (u >> (8u * f->size - 1u)) != 0u) {
        (void)snprintf(buf, n, "-%lu", ((1ul << (8u * f->size)) - u));
    } else {
        (void)snprintf(buf, n, "%luu", u);
    }
}

/* The primitives of a [plan] file (firmware/port/host/ctl_plan.h): no scenario key, so not in
 * the key table; written under the base family's flag as its keys are. */
static void emit_prims(FILE *out, const app_config_t *cfg)
{
#if APP_LAWS_BASE
    if (cfg->base.n_prims == 0u) {
        return;
    }
    fprintf(out, "#if APP_LAWS_BASE\n    cfg->base.n_prims = %luu;\n",
            (unsigned long)cfg->base.n_prims);
    for (uint32_t k = 0u; k < cfg->base.n_prims; ++k) {
        const app_base_prim_t *p = &cfg->base.prims[k];
        fprintf(out, "    cfg->base.prims[%lu] = (app_base_prim_t){%af, %af, %luu};\n",
                (unsigned long)k, (double)p->v_m_s, (double)p->w_rad_s, (unsigned long)p->ticks);
    }
    fprintf(out, "#endif\n");
#else
    (void)out;
    (void)cfg;
#endif
}

/* The body of one scenario's function. 0, or 2 after one line on stderr. */
static int emit(FILE *out, const char *path, const char *storage, const char *fn)
{
    char err[512], val[64];
    app_config_t cfg;
    ctl_scenario_port_t port;
    if (ctl_scenario_load_port(path, &cfg, &port, err, sizeof err) != ctl_scenario_ok) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    double dur_s = 0.0;
    (void)ini_parse(path, dur_handler, &dur_s);
    const double periods = floor(dur_s / (double)APP_TS_S + 0.5);
    fprintf(out, "\n/* %s */\n%svoid %s(app_config_t *cfg, pil_port_cfg_t *port)\n{\n", path,
            storage, fn);
    fprintf(out, "    app_config_default(cfg);\n");
    for (size_t i = 0u; i < ctl_scenario_field_count(); ++i) {
        ctl_scenario_field_t f;
        (void)ctl_scenario_field_get(i, &f);
        const unsigned char *base = f.port ? (const unsigned char *)&port : (const unsigned char *)&cfg;
        const unsigned joints = f.suffix != NULL ? f.n_fields : 1u;
        if (f.guard != NULL) { /* a law family's field: only in an image that links it */
            fprintf(out, "#if %s\n", f.guard);
        }
        for (unsigned j = 0u; j < joints; ++j) {
            literal(&f, base + f.offset + j * f.stride, val, sizeof val);
            if (f.port) {
                fprintf(out, "    port->%s = %s;\n", f.member, val);
            } else if (f.suffix != NULL && j >= (unsigned)APP_N_JOINTS) {
                /* a joint beyond two: only in an image with that many (APP_MAX_JOINTS_IMAGE) */
                fprintf(out, "#if APP_MAX_JOINTS > %u\n    cfg->%s[%u]%s = %s;\n#endif\n", j,
                        f.member, j, f.suffix, val);
            } else if (f.suffix != NULL) {
                fprintf(out, "    cfg->%s[%u]%s = %s;\n", f.member, j, f.suffix, val);
            } else {
                fprintf(out, "    cfg->%s = %s;\n", f.member, val);
            }
        }
        if (f.guard != NULL) {
            fprintf(out, "#endif\n");
        }
    }
    emit_prims(out, &cfg);
    fprintf(out, "    port->n_periods = %.0fu;\n}\n", periods > 4e9 ? 4e9 : periods);
    return 0;
}

int main(int argc, char **argv)
{
    const int table = argc >= 3 && strcmp(argv[1], "--table") == 0;
    if ((!table && argc != 3) || (table && argc < 3)) {
        fputs("usage: " PROG " SCENARIO OUT.c | " PROG " --table OUT.c SCENARIO...\n", stderr);
        return 2;
    }
    const char *out_path = argv[2];
    FILE *out = fopen(out_path, "w");
    if (out == NULL) {
        fprintf(stderr, PROG ": cannot write %s\n", out_path);
        return 1;
    }
    fprintf(out, "/* Generated by " PROG " (firmware/port/mps2_an386/pil_gen_config.c): do not "
                 "edit. */\n#include <stddef.h>\n\n#include \"firmware/port/mps2_an386/pil_config.h\"\n");
    int rc = 0;
    if (!table) {
        char name[128];
        const char *b = strrchr(argv[1], '/');
        b = b != NULL ? b + 1 : argv[1];
        size_t n = strcspn(b, ".");
        n = n < sizeof name - 1u ? n : sizeof name - 1u;
        memcpy(name, b, n);
        name[n] = '\0';
        fprintf(out, "\nconst char pil_scenario_name[] = \"%s\";\n", name);
        rc = emit(out, argv[1], "", "pil_config_get");
    } else {
        unsigned n = 0u;
        char fn[32], *ok = calloc((size_t)argc, 1u);
        for (int i = 3; i < argc; ++i) {
            (void)snprintf(fn, sizeof fn, "pil_config_get_%d", i - 3);
            ok[i] = (char)(emit(out, argv[i], "static ", fn) == 0);
        }
        fprintf(out, "\nconst pil_config_entry_t pil_config_table[] = {\n");
        for (int i = 3; i < argc; ++i) {
            if (ok[i]) {
                fprintf(out, "    {\"%s\", pil_config_get_%d},\n", argv[i], i - 3);
                n++;
            }
        }
        fprintf(out, "    {NULL, NULL}\n};\nconst unsigned pil_config_table_n = %uu;\n", n);
        free(ok);
    }
    if (fclose(out) != 0) {
        fprintf(stderr, PROG ": error writing %s\n", out_path);
        rc = 1;
    }
    if (rc != 0) {
        (void)remove(out_path); /* no half-written source for make to pick up */
    }
    return rc;
}
