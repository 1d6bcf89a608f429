/* The multi-body plant's state read, run once per control period after mj_step and
 * mj_kinematics (lkbench/vehicle/multibody.py, MultibodyPlant._read_state).
 *
 * Built into the extension module lkbench.vehicle._tire with tire.c (setup.py); tire.py
 * loads it and multibody.py calls it through ctypes. Reading the state takes some twenty
 * small numpy and float operations; here it is one call (docs/model.md, "Speed").
 *
 * Frames: world = MuJoCo's (ISO 8855: x forward at yaw 0, y left, z up). R is the
 * chassis body's rotation (xmat, row-major: world = R local), o its origin (the chassis
 * free joint's qpos), v its linear velocity (world axes) and w its angular velocity
 * (chassis axes), both from the free joint's qvel; p_cg the CG in chassis axes.
 *   CG:        r = o + R p_cg;  yaw psi = atan2(R_10, R_00);
 *   velocity:  v_cg = v + R (w x p_cg), in vehicle axes (the horizontal axes turned by psi)
 *              v_x = cos(psi) v_cg,x + sin(psi) v_cg,y,  v_y = -sin(psi) v_cg,x + cos(psi) v_cg,y;
 *   yaw rate:  (R w)_z;
 *   road-wheel angle of a knuckle (rotation Q): the angle of its wheel axis (local y) in
 *              the chassis x-y plane, atan2(-a_x, a_y) with a = R^T Q e_y (left > 0);
 *   loop gap:  the largest Euclidean norm of the residual rows (efc_pos) of one loop
 *              equality [m];
 *   travel:    height of a wheel centre above the chassis origin along the chassis z axis,
 *              minus its height in the design position [m] (> 0 towards bump);
 *   rack force: the constraint force of the rack drive's row (efc_force) [N].
 * Every expression keeps the order of operations of the Python it replaced, so the results
 * are the same to the last bit (no floating-point contraction: setup.py).
 */
#include <math.h>

#include <mujoco/mujoco.h>

/* layout: the ids and addresses the read needs (written by multibody.py) */
enum {
  LK_CS_CHASSIS, LK_CS_QPOSADR, LK_CS_DOFADR, LK_CS_KNUCKLE_L, LK_CS_KNUCKLE_R,
  LK_CS_WHEEL, /* four wheel bodies */
  LK_CS_RACK_ROW = LK_CS_WHEEL + 4, LK_CS_NLOOP,
  LK_CS_LOOPS /* then per loop equality: first row, rows */
};
/* constants: p_cg in chassis axes [m], then the four design heights [m] */
enum { LK_CC_CG, LK_CC_DESIGN = LK_CC_CG + 3, LK_CC_N = LK_CC_DESIGN + 4 };
/* out */
enum {
  LK_CO_X, LK_CO_Y, LK_CO_YAW, LK_CO_VX, LK_CO_VY, LK_CO_YAW_RATE, LK_CO_STEER_L,
  LK_CO_STEER_R, LK_CO_LOOP_GAP, LK_CO_TRAVEL, LK_CO_RACK_FORCE = LK_CO_TRAVEL + 4, LK_CO_N
};

/* What this build assumes: sizes of the layout header, the constants and the outputs. */
void lk_chassis_build_info(int out[3]) {
  out[0] = LK_CS_LOOPS;
  out[1] = LK_CC_N;
  out[2] = LK_CO_N;
}

/* Row-major 3x3 R times v. */
static void lk_rotate(const mjtNum* r, const double v[3], double out[3]) {
  out[0] = r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
  out[1] = r[3] * v[0] + r[4] * v[1] + r[5] * v[2];
  out[2] = r[6] * v[0] + r[7] * v[1] + r[8] * v[2];
}

static double lk_road_wheel_angle(const mjtNum* r, const mjtNum* q) {
  double along_x = r[0] * q[1] + r[3] * q[4] + r[6] * q[7];
  double along_y = r[1] * q[1] + r[4] * q[4] + r[7] * q[7];
  return atan2(-along_x, along_y);
}

/* The state and signals of the header comment in out (LK_CO_N values). Returns the number
 * of MuJoCo warnings raised so far (then out is not written): the caller reports them; or
 * -1 (out not written) if the constraint rows of the layout are not all there (an equality
 * disabled or inactive). */
int lk_chassis_state(const mjData* d, const int* layout, const double* constants,
                     double* out) {
  int warnings = 0;
  for (int i = 0; i < mjNWARNING; i++) {
    warnings += d->warning[i].number;
  }
  if (warnings) {
    return warnings;
  }
  const int* loops = layout + LK_CS_LOOPS;
  int rows = layout[LK_CS_RACK_ROW] + 1;
  for (int e = 0; e < layout[LK_CS_NLOOP]; e++) {
    int end = loops[2 * e] + loops[2 * e + 1];
    rows = end > rows ? end : rows;
  }
  if (rows > d->nefc) {
    return -1;
  }
  int chassis = layout[LK_CS_CHASSIS];
  const mjtNum* r = d->xmat + 9 * chassis;
  const mjtNum* origin = d->qpos + layout[LK_CS_QPOSADR];
  const mjtNum* vel = d->qvel + layout[LK_CS_DOFADR];
  const double* p = constants + LK_CC_CG;
  double cg[3], w_cross_p[3], v_rel[3], w_world[3];
  lk_rotate(r, p, cg);
  w_cross_p[0] = vel[4] * p[2] - vel[5] * p[1];
  w_cross_p[1] = vel[5] * p[0] - vel[3] * p[2];
  w_cross_p[2] = vel[3] * p[1] - vel[4] * p[0];
  lk_rotate(r, w_cross_p, v_rel);
  double yaw = atan2(r[3], r[0]);
  double c = cos(yaw), s = sin(yaw);
  double vx_world = vel[0] + v_rel[0], vy_world = vel[1] + v_rel[1];
  lk_rotate(r, vel + 3, w_world);
  out[LK_CO_X] = origin[0] + cg[0];
  out[LK_CO_Y] = origin[1] + cg[1];
  out[LK_CO_YAW] = yaw;
  out[LK_CO_VX] = c * vx_world + s * vy_world;
  out[LK_CO_VY] = -s * vx_world + c * vy_world;
  out[LK_CO_YAW_RATE] = w_world[2];
  out[LK_CO_STEER_L] = lk_road_wheel_angle(r, d->xmat + 9 * layout[LK_CS_KNUCKLE_L]);
  out[LK_CO_STEER_R] = lk_road_wheel_angle(r, d->xmat + 9 * layout[LK_CS_KNUCKLE_R]);

  double largest = 0.0;
  for (int e = 0; e < layout[LK_CS_NLOOP]; e++) {
    const mjtNum* pos = d->efc_pos + loops[2 * e];
    double square = 0.0;
    for (int k = 0; k < loops[2 * e + 1]; k++) {
      square += pos[k] * pos[k];
    }
    largest = square > largest ? square : largest;
  }
  out[LK_CO_LOOP_GAP] = sqrt(largest);

  const mjtNum* o = d->xpos + 3 * chassis;
  for (int i = 0; i < 4; i++) {
    const mjtNum* x = d->xpos + 3 * layout[LK_CS_WHEEL + i];
    double height = r[2] * (x[0] - o[0]) + r[5] * (x[1] - o[1]) + r[8] * (x[2] - o[2]);
    out[LK_CO_TRAVEL + i] = height - constants[LK_CC_DESIGN + i];
  }
  out[LK_CO_RACK_FORCE] = d->efc_force[layout[LK_CS_RACK_ROW]];
  return 0;
}
