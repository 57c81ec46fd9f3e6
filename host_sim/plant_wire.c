/* plant_wire.c - see plant_wire.h. */
#include "host_sim/plant_wire.h"

#include <math.h>

#include "host_sim/plant_ops.h"

/* plant_wire_input copies modes by number and indexes both arrays with one loop. */
typedef char plant_wire_same_actuators[(PLANT_MAX_ACT == WIRE_MAX_JOINTS) ? 1 : -1];
typedef char plant_wire_same_modes[((int)plant_in_off == (int)wire_mode_off &&
                                    (int)plant_in_voltage == (int)wire_mode_voltage &&
                                    (int)plant_in_torque == (int)wire_mode_torque &&
                                    (int)plant_in_velocity == (int)wire_mode_velocity)
                                       ? 1
                                       : -1];

/* plant_wire_state copies the camera's point statuses by number. */
typedef char plant_wire_same_points[(CAMERA_MAX_POINTS == WIRE_MAX_POINTS &&
                                     CAMERA_PT_OK == WIRE_PT_OK &&
                                     CAMERA_PT_BEHIND == WIRE_PT_BEHIND &&
                                     CAMERA_PT_OUTSIDE == WIRE_PT_OUTSIDE)
                                        ? 1
                                        : -1];

int32_t plant_wire_counter_i32(uint32_t w)
{
    return (w <= (uint32_t)INT32_MAX) ? (int32_t)w : -(int32_t)(~w) - 1;
}

static int16_t sat_i16(int32_t v)
{
    return (int16_t)(v > 32767 ? 32767 : v < -32768 ? -32768 : v);
}

void plant_wire_state(plant_t *plant, const plant_sensors_t *sens, wire_state_t *out)
{
    const plant_ops_t *ops = plant_ops_of(plant->cfg.kind);
    int32_t raw[WIRE_N_JOINTS] = {sens->force_raw[0], sens->force_raw[1]};
    if (ops != NULL && ops->wire_force_raw != NULL) {
        ops->wire_force_raw(plant, sens, raw); /* the motor bench: channel 0 is i_a */
    }
    const unsigned n = ops != NULL ? (unsigned)ops->n_joints : (unsigned)WIRE_N_JOINTS;
    out->n_joints = (uint8_t)n;
    for (unsigned j = 0; j < n; ++j) {
        out->enc_gray[j] = (uint16_t)(sens->enc_gray[j] & 0xFFFFu);
        out->enc_incr_counts[j] = plant_wire_counter_i32(sens->enc_incr_counts[j]);
    }
    for (unsigned j = 0; j < WIRE_N_JOINTS; ++j) { /* two wheels, two force axes */
        out->wheel_counts[j] = plant_wire_counter_i32(sens->wheel_counts[j]);
        out->force_raw[j] = sat_i16(raw[j]);
    }
    out->img = (wire_image_t){0};
    if (sens->camera_points > 0) { /* the camera's image: its coordinates as floats */
        const unsigned np = sens->camera_points < WIRE_MAX_POINTS ? (unsigned)sens->camera_points
                                                                    : (unsigned)WIRE_MAX_POINTS;
        out->img.n_points = (uint8_t)np;
        out->img.frame = sens->camera.frame;
        for (unsigned i = 0; i < np; ++i) {
            out->img.pt_status[i] = sens->camera.status[i];
            out->img.xy[i][0] = (float)sens->camera.s[i][0];
            out->img.xy[i][1] = (float)sens->camera.s[i][1];
        }
    }
}

int plant_wire_input(plant_t *plant, const wire_cmd_t *cmd, plant_input_t *in)
{
    int bad = 0;
    const plant_ops_t *ops = plant_ops_of(plant->cfg.kind);
    const unsigned n = ops != NULL ? (unsigned)ops->n_joints : (unsigned)WIRE_N_JOINTS;
    plant_wire_input_off(in); /* the joints beyond the kind's: off */
    in->brake = (cmd->flags & WIRE_CMD_FLAG_BRAKE) != 0u;
    for (unsigned j = 0; j < n; ++j) {
        in->act[j].mode = (plant_in_mode_t)cmd->mode[j];
        in->act[j].value = (double)cmd->u[j];
        /* !(|u| <= limit) is also true for NaN */
        if (cmd->mode[j] != (uint8_t)wire_mode_off &&
            !(fabs(in->act[j].value) <= plant->cfg.cmd_limit)) {
            bad = 1;
        }
    }
    if (bad) {
        plant_wire_input_off(in);
        if (plant->err.cmd_rejected < UINT32_MAX) {
            plant->err.cmd_rejected++;
        }
    }
    return bad;
}

void plant_wire_input_off(plant_input_t *in)
{
    in->brake = 1; /* no valid command: the plant is safed */
    for (unsigned j = 0; j < PLANT_MAX_ACT; ++j) {
        in->act[j].mode = plant_in_off;
        in->act[j].value = 0.0;
    }
}
