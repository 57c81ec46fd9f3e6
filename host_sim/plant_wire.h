/* plant_wire.h - the plant's side of the wire contract: one reading of the plant's sensors
 * (plant_sense) -> the raw words of a wire_state_t, and a wire_cmd_t -> the plant's input.
 *
 * The ONE place that maps between host_sim/plant.h and msgs/wire.h. `host_sim serve` (the
 * simulator process) and the in-process harness (tools/harness/harness.c) both call it, so a
 * lockstep run over a link and the harness run of the same scenario feed the controller the
 * same words (bit for bit).
 *
 * Mapping (plant_wire_state):
 *   n_joints           = the kind's joints (plant_ops.h n_joints: 2, planar3_kin 3, scara_kin 4);
 *                        the encoder words of joints 0 .. n_joints - 1, the entries beyond left 0
 *   enc_gray[j]        = low 16 bits of the Gray-coded absolute encoder word
 *   enc_incr_counts[j] = the free-running incremental counter, as an int32 two's complement word
 *   wheel_counts[j]    = the free-running wheel counter, likewise
 *   force_raw[j]       = force sensor counts, saturated to int16 [-32768, 32767]
 *   motor kind only: force_raw[0] = analog channel 0 = the armature current i_a (true, A) in
 *                    counts of the force sensor's LSB ([sensors] force_lsb_n amperes per count),
 *                    with its noise, bias and range, saturated to int16 (the Problem 5.3 current
 *                    loop in the firmware reads it: firmware/app/ctl_current.c); the kind's
 *                    wire_force_raw (host_sim/plant_ops.h, host_sim/plant_motor.c) says so.
 *   img                = the camera's image (plant kinds with a [camera]: n_points of them,
 *                        its frame number, per point its status and X, Y rounded to float; the
 *                        camera reports 0 for a point whose status is not ok), else all 0
 * plant_wire_input sets brake from the command's WIRE_CMD_FLAG_BRAKE; plant_wire_input_off (no
 * valid command, or a refused one) sets it too: the plant is safed.
 * plant_wire_input reads the kind's n_joints joints of the command (the joints beyond: off).
 * seq, cmd_seq, t_cmd_rx_ns, t_send_ns and status are the caller's and are left untouched.
 *
 * Cost: a few dozen integer operations; motor kind: one more sensors_force_counts (one Gaussian
 * draw when force_noise_n > 0). Cannot fail.
 */
#ifndef HOST_SIM_PLANT_WIRE_H
#define HOST_SIM_PLANT_WIRE_H

#include "host_sim/plant.h"
#include "msgs/wire.h"

/* Fills the sensor words of *out from sens, the reading plant_sense(plant, sens) just returned.
 * Call it exactly once per plant_sense: for the motor kind it draws the current channel's noise
 * from the plant's PRNG (plant->rng), so the draw order is part of the deterministic sequence. */
void plant_wire_state(plant_t *plant, const plant_sensors_t *sens, wire_state_t *out);

/* A free-running uint32 counter word as the wire's int32 two's complement word (the same 32
 * bits: 0xFFFFFFFF -> -1), without an implementation-defined cast. Cannot fail. */
int32_t plant_wire_counter_i32(uint32_t word);

/* Command -> plant input, per actuator: mode (wire_mode_t and plant_in_mode_t have the same
 * numbering, wire.h/plant.h) and value u (float -> double, exact). A mode the plant does not
 * accept, including a number >= WIRE_MODE_COUNT, is passed on: plant_step counts it in
 * err.bad_input_mode and acts as off.
 * Range check: if any actuator whose mode is not off has a u that is not finite or
 * |u| > plant->cfg.cmd_limit ([plant] cmd_limit, default 8000), the whole command is rejected:
 * *in = plant_wire_input_off (the plant safed for the period: zero input, as the simulator's
 * watchdog), plant->err.cmd_rejected counted, returns 1. Else returns 0. Cannot fail. The
 * simulator process and the harness both call it, so lockstep == harness holds for rejections. */
int plant_wire_input(plant_t *plant, const wire_cmd_t *cmd, plant_input_t *in);

/* The safe input: every actuator off, value 0 (the simulator's watchdog, serve.h). */
void plant_wire_input_off(plant_input_t *in);

#endif /* HOST_SIM_PLANT_WIRE_H */
