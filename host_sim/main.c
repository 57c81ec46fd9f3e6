/* host_sim - the plant simulator command. A thin dispatcher: each subcommand is one function
 * of (argc, argv) returning the exit status (0 ok, 1 runtime failure, 2 bad usage or input).
 * `host_sim serve` (the LCM/CAN process) is added as one more entry of the table. */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "host_sim/arm2_plant.h"
#include "host_sim/log.h"
#include "host_sim/motor.h"
#include "host_sim/plant.h"
#include "host_sim/scenario.h"
#include "host_sim/serve.h"
#include "msgs/host/cli.h"
#include "msgs/host/version.h"

static const char usage[] =
    "usage: host_sim COMMAND [options]\n"
    "\n"
    "commands:\n"
    "  model arm2 --scenario F   rows 'q1 q2 dq1 dq2 tau1 tau2' (rad, rad/s, joint-side N m) on\n"
    "                            stdin -> rows 'ddq1 ddq2 B11 B12 B22 g1 g2' (rad/s^2, kg m^2,\n"
    "                            N m), %.17g: rigid-body model of the scenario's [arm2] with\n"
    "                            motor masses and rotor inertias; friction, payload and motor\n"
    "                            electrics excluded\n"
    "  model motor --scenario F  rows 'i_a w_m theta_m v_amp z_pi v_c' (A, rad/s, rad, V, V s,\n"
    "                            V; the standalone state of host_sim/motor.h and the drive\n"
    "                            reference) -> rows 'di_a dw_m dtheta_m dv_amp dz_pi i_a c_m'\n"
    "                            (derivatives, then the current flowing, A, and the motor\n"
    "                            torque, N m) for the scenario's [motor], no load\n"
    "  model scara --scenario F  rows 'q1 q2 d3 q4 dq1 dq2 dd3 dq4 tau1 tau2 f3 tau4' -> rows\n"
    "                            'ddq1 ddq2 ddd3 ddq4 B11 B12 B14 B22 B24 B33 B44 g3': the SCARA\n"
    "                            of Problem 7.3 (links 1, 2 of [arm2], the last link of\n"
    "                            [scara]), friction excluded\n"
    "  run --scenario F [--log OUT.csv] [--duration S]\n"
    "                            open-loop run with the scenario's constant [input], CSV log\n"
    "                            (default stdout; columns in host_sim/log.h)\n"
    "  serve --scenario F [--link URL] [--mode lockstep|realtime] ...\n"
    "                            the simulator process over LCM/SocketCAN (host_sim serve --help)\n"
    "  bench --scenario F [--duration S]\n"
    "                            headless run as fast as possible; prints the real-time factor\n"
    "                            and the ns per control period\n"
    "  values --scenario F SECTION.KEY...\n"
    "                            each key's number as the scenario readers parse it (pi forms\n"
    "                            too; any section, the controller's as well), one line per key:\n"
    "                            %.17g, or '-' when the file does not set it\n"
    "\n"
    "options:\n"
    "  -s, --scenario F   scenario file (INI, docs/scenario-format.md)\n"
    "  -l, --log F        CSV output ('-' = stdout)\n"
    "  -d, --duration S   override [sim] duration_s\n"
    "      --set SECTION.KEY=VALUE\n"
    "                     a scenario value over the file's, checked as the file's (e.g.\n"
    "                     --set arm2.m_load_kg=2; repeatable, up to 32)\n"
    "  -h, --help         this text\n"
    "      --version      the program's version\n"
    "exit status: 0 ok, 1 runtime error, 2 bad usage or bad scenario (one-line message)\n";

typedef struct {
    char prog[64]; /* "host_sim run", "host_sim model arm2": the name --help has */
    const char *scenario;
    scenario_sets_t sets; /* --set overrides (pointers into argv) */
    const char *log;
    double duration_s;
    int have_duration;
    int first; /* argv index of the first operand (values) */
} opts_t;

/* cmd names the command in messages ("run", "bench", "model arm2"); operands: 1 if the command
 * takes operands after its options (values). */
/* cmd names the command in messages ("run", "bench", "model arm2"); operands: 1 if the command
 * takes operands after its options (values). */
static int parse_opts(const char *cmd, int argc, char **argv, int operands, opts_t *o)
{
    enum { opt_set = 256, opt_version };
    static const struct option longopts[] = {{"scenario", required_argument, NULL, 's'},
                                             {"log", required_argument, NULL, 'l'},
                                             {"duration", required_argument, NULL, 'd'},
                                             {"set", required_argument, NULL, opt_set},
                                             {"version", no_argument, NULL, opt_version},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    int ch;
    memset(o, 0, sizeof(*o));
    snprintf(o->prog, sizeof o->prog, "host_sim %s", cmd);
    o->log = "-";
    optind = 1;
    opterr = 0;
    while ((ch = getopt_long(argc, argv, ":s:l:d:h", longopts, NULL)) != -1) {
        switch (ch) {
        case 's':
            o->scenario = optarg;
            break;
        case 'l':
            o->log = optarg;
            break;
        case 'd': {
            char *end;
            o->duration_s = strtod(optarg, &end);
            if (*end != '\0' || !(o->duration_s >= 0.0)) {
                fprintf(stderr, "%s: --duration: expected seconds >= 0, got '%s'\n", o->prog,
                        optarg);
                return 2;
            }
            o->have_duration = 1;
            break;
        }
        case opt_set:
            if (scenario_sets_add(&o->sets, optarg) != 0) {
                fprintf(stderr, "%s: --set %s: expected at most %d overrides\n", o->prog, optarg,
                        SCENARIO_SET_MAX);
                return 2;
            }
            break;
        case opt_version:
            fputs(BENCH_VERSION_LINE("host_sim"), stdout);
            return -1;
        case 'h':
            fputs(usage, stdout);
            return -1;
        default:
            cli_opt_error(stderr, o->prog, ch, optopt, argv, optind);
            return 2;
        }
    }
    o->first = optind;
    return cli_args_end(stderr, o->prog, operands ? optind : argc, argv, optind, o->scenario);
}

static int load(const opts_t *o, scenario_t *s)
{
    char err[512];
    if (scenario_load_sets(o->scenario, &o->sets, s, err, sizeof(err)) != 0) {
        fprintf(stderr, "%s: %s\n", o->prog, err);
        return 2;
    }
    if (o->have_duration) {
        s->duration_s = o->duration_s;
    }
    return 0;
}

static int cmd_model_arm2(const scenario_t *s)
{
    arm2_plant_params_t p = s->plant.arm;
    arm2_plant_t arm;
    char line[1024];
    long lineno = 0;
    p.m_load_kg = 0.0;
    p.f_v_nm_s_rad[0] = 0.0;
    p.f_v_nm_s_rad[1] = 0.0;
    if (arm2_plant_init(&arm, &p, arm2_plant_drive_torque, NULL) != 0) {
        fputs("host_sim: invalid [arm2] parameters\n", stderr);
        return 2;
    }
    while (fgets(line, sizeof(line), stdin) != NULL) {
        double v[6], qdd[2], b[2][2], g[2];
        char extra;
        ++lineno;
        if (strspn(line, " \t\r\n") == strlen(line) || line[0] == '#') {
            continue;
        }
        if (sscanf(line, "%lf %lf %lf %lf %lf %lf %c", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                   &extra) != 6) {
            fprintf(stderr, "host_sim model: stdin:%ld: expected 6 numbers 'q1 q2 dq1 dq2 tau1 "
                    "tau2'\n", lineno);
            return 2;
        }
        arm2_plant_accel(&arm, v, v + 2, v + 4, NULL, qdd);
        arm2_plant_inertia(&arm, v, b);
        arm2_plant_gravity(&arm, v, g);
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", qdd[0], qdd[1], b[0][0], b[0][1],
               b[1][1], g[0], g[1]);
    }
    return ferror(stdout) ? 1 : 0;
}

/* rows 'q1 q2 d3 q4 dq1 dq2 dd3 dq4 tau1 tau2 f3 tau4' -> 'ddq1 ddq2 ddd3 ddq4 B11 B12 B14 B22
 * B24 B33 B44 g3' (the scenario's [arm2] links 1, 2 and [scara] last link, friction excluded). */
static int cmd_model_scara(const scenario_t *s)
{
    arm2_plant_params_t p = s->plant.arm;
    scara_last_link_t last = s->plant.scara_last;
    char line[1024];
    long lineno = 0;
    p.f_v_nm_s_rad[0] = 0.0;
    p.f_v_nm_s_rad[1] = 0.0;
    last.f_v3_n_s_m = 0.0;
    last.f_v4_nm_s_rad = 0.0;
    if (scara_plant_check(&p, &last) != 0) {
        fputs("host_sim: invalid [arm2] or [scara] parameters\n", stderr);
        return 2;
    }
    while (fgets(line, sizeof(line), stdin) != NULL) {
        double v[12], qdd[4], b[4][4], h[4];
        const double zero[4] = {0.0, 0.0, 0.0, 0.0};
        char extra;
        ++lineno;
        if (strspn(line, " \t\r\n") == strlen(line) || line[0] == '#') {
            continue;
        }
        if (sscanf(line, "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %c", &v[0], &v[1],
                   &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10], &v[11],
                   &extra) != 12) {
            fprintf(stderr, "host_sim model: stdin:%ld: expected 12 numbers 'q1 q2 d3 q4 dq1 dq2 "
                    "dd3 dq4 tau1 tau2 f3 tau4'\n", lineno);
            return 2;
        }
        scara_plant_accel(&p, &last, v, v + 4, v + 8, qdd);
        scara_plant_inertia(&p, &last, v, b);
        scara_plant_bias(&p, &last, v, zero, h);
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
               qdd[0], qdd[1], qdd[2], qdd[3], b[0][0], b[0][1], b[0][3], b[1][1], b[1][3],
               b[2][2], b[3][3], h[2]);
    }
    return ferror(stdout) ? 1 : 0;
}

static int cmd_model_motor(const scenario_t *s)
{
    char line[1024];
    long lineno = 0;
    if (motor_params_check(&s->plant.motor) != 0) {
        fputs("host_sim: invalid [motor] parameters\n", stderr);
        return 2;
    }
    while (fgets(line, sizeof(line), stdin) != NULL) {
        double x[motor_nx], dx[motor_nx], vc;
        motor_out_t out;
        char extra;
        ++lineno;
        if (strspn(line, " \t\r\n") == strlen(line) || line[0] == '#') {
            continue;
        }
        if (sscanf(line, "%lf %lf %lf %lf %lf %lf %c", &x[motor_x_i_a], &x[motor_x_w_m],
                   &x[motor_x_theta_m], &x[motor_x_v_amp], &x[motor_x_z_pi], &vc, &extra) != 6) {
            fprintf(stderr, "host_sim model: stdin:%ld: expected 6 numbers 'i_a w_m theta_m "
                    "v_amp z_pi v_c'\n",
                    lineno);
            return 2;
        }
        motor_deriv(&s->plant.motor, x, vc, 0.0, dx, &out);
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", dx[motor_x_i_a], dx[motor_x_w_m],
               dx[motor_x_theta_m], dx[motor_x_v_amp], dx[motor_x_z_pi], out.i_a_a,
               out.c_m_nm);
    }
    return ferror(stdout) ? 1 : 0;
}

static long n_periods(const scenario_t *s)
{
    return (long)(s->duration_s / s->plant.period_s + 0.5);
}

static int cmd_run(const scenario_t *s, const opts_t *o)
{
    static plant_t plant; /* large; static storage keeps it off the stack (host only) */
    plant_sensors_t sens;
    simlog_t log;
    long k, n = n_periods(s);
    if (plant_init(&plant, &s->plant) != 0) {
        fputs("host_sim: plant_init failed\n", stderr);
        return 2;
    }
    if (log_open(&log, o->log, &s->plant) != 0) {
        fprintf(stderr, "%s: cannot write %s: %s\n", o->prog, o->log, strerror(errno));
        return 1;
    }
    plant_sense(&plant, &sens);
    log_row(&log, &sens);
    for (k = 0; k < n; ++k) {
        plant_step(&plant, &s->input);
        plant_sense(&plant, &sens);
        if (log_row(&log, &sens) != 0) {
            break;
        }
    }
    if (log_close(&log) != 0) {
        fprintf(stderr, "%s: cannot write %s: %s\n", o->prog, o->log, strerror(errno));
        return 1;
    }
    if (plant.err.non_finite || plant.err.bad_input_mode || plant.err.bad_input_value) {
        fprintf(stderr, "host_sim: errors: non_finite %lu, bad_input_mode %lu, bad_input_value %lu\n",
                (unsigned long)plant.err.non_finite, (unsigned long)plant.err.bad_input_mode,
                (unsigned long)plant.err.bad_input_value);
    }
    return 0;
}

static int cmd_values(const opts_t *o, int argc, char **argv)
{
    const size_t n = (size_t)(argc - o->first);
    double *v = calloc(n + 1u, sizeof *v);
    int *found = calloc(n + 1u, sizeof *found);
    char err[512];
    int rc = 0;
    if (n == 0u) {
        fputs("host_sim values: expected SECTION.KEY operands after the options (see host_sim "
              "--help)\n", stderr);
        rc = 2;
    } else if (v == NULL || found == NULL) {
        fputs("host_sim values: out of memory\n", stderr);
        rc = 1;
    } else if (scenario_numbers(o->scenario, &o->sets, (const char *const *)(argv + o->first), n,
                                v, found, err, sizeof err) != 0) {
        fprintf(stderr, "%s: %s\n", o->prog, err);
        rc = 2;
    } else {
        for (size_t i = 0u; i < n; ++i) {
            if (found[i]) {
                printf("%.17g\n", v[i]);
            } else {
                puts("-");
            }
        }
        rc = ferror(stdout) ? 1 : 0;
    }
    free(v);
    free(found);
    return rc;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmd_bench(const scenario_t *s)
{
    static plant_t plant;
    plant_sensors_t sens;
    long k, n = n_periods(s);
    double t0, wall, checksum = 0.0;
    if (plant_init(&plant, &s->plant) != 0) {
        fputs("host_sim: plant_init failed\n", stderr);
        return 2;
    }
    if (n < 1) {
        n = 1;
    }
    t0 = now_s();
    for (k = 0; k < n; ++k) {
        plant_step(&plant, &s->input);
        plant_sense(&plant, &sens); /* what a serving loop does every period */
        checksum += sens.truth.q_rad[0];
    }
    wall = now_s() - t0;
    printf("kind %s, %d RK4 substeps per %.3g ms period, %ld periods (%.3g s simulated)\n",
           plant_kind_name(s->plant.kind), s->plant.substeps, s->plant.period_s * 1e3, n,
           (double)n * s->plant.period_s);
    printf("real-time factor: %.0f\n", (double)n * s->plant.period_s / wall);
    printf("ns per control period: %.0f\n", wall * 1e9 / (double)n);
    printf("checksum: %.6g\n", checksum);
    return 0;
}

int main(int argc, char **argv)
{
    opts_t o;
    scenario_t s;
    int rc;
    const char *cmd = argc > 1 ? argv[1] : "";
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "help") == 0) {
        fputs(usage, stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0) {
        fputs(BENCH_VERSION_LINE("host_sim"), stdout);
        return 0;
    }
    if (strcmp(cmd, "model") == 0) {
        static const char *const models[] = {"arm2", "motor", "scara"};
        static const char *const names[] = {"model arm2", "model motor", "model scara"};
        int m = -1;
        for (int i = 0; i < 3 && argc >= 3; ++i) {
            m = strcmp(argv[2], models[i]) == 0 ? i : m;
        }
        if (m < 0) {
            fprintf(stderr, "host_sim model: expected 'arm2', 'motor' or 'scara' after 'model', "
                    "got '%s' (see host_sim --help)\n", argc < 3 ? "" : argv[2]);
            return 2;
        }
        rc = parse_opts(names[m], argc - 2, argv + 2, 0, &o);
        if (rc != 0) {
            return rc < 0 ? 0 : rc;
        }
        if ((rc = load(&o, &s)) != 0) {
            return rc;
        }
        return m == 0 ? cmd_model_arm2(&s) : m == 1 ? cmd_model_motor(&s) : cmd_model_scara(&s);
    }
    if (strcmp(cmd, "serve") == 0) {
        return serve_main(argc - 1, argv + 1);
    }
    if (strcmp(cmd, "values") == 0) {
        rc = parse_opts(cmd, argc - 1, argv + 1, 1, &o);
        return rc != 0 ? (rc < 0 ? 0 : rc) : cmd_values(&o, argc - 1, argv + 1);
    }
    if (strcmp(cmd, "run") == 0 || strcmp(cmd, "bench") == 0) {
        rc = parse_opts(cmd, argc - 1, argv + 1, 0, &o);
        if (rc != 0) {
            return rc < 0 ? 0 : rc;
        }
        if ((rc = load(&o, &s)) != 0) {
            return rc;
        }
        return strcmp(cmd, "run") == 0 ? cmd_run(&s, &o) : cmd_bench(&s);
    }
    if (argc < 2) {
        fputs("host_sim: no command given (want model arm2|model motor|model scara|run|serve|bench|values; "
              "see host_sim --help)\n", stderr);
    } else {
        fprintf(stderr, "host_sim: unknown command '%s' (want model arm2|model motor|model scara|run|serve|"
                "bench|values; see host_sim --help)\n", cmd);
    }
    return 2;
}
