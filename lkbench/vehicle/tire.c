/* Point-contact tire force element for lkbench, with the rolling resistance of the tires
 * and the aerodynamic drag of the body, run inside MuJoCo's passive-force stage.
 *
 * Built with the package as the extension module lkbench.vehicle._tire (setup.py) and
 * installed as mjcb_passive by lkbench/vehicle/tire.py. It acts only on models that
 * carry a custom numeric field named "lkbench_tire" (layout below, written by tire.py)
 * or "lkbench_drag" (written by resistance.py), so other MuJoCo models in the same
 * process are untouched.
 *
 * The module is not linked against libmujoco (its path differs between the build and the
 * installation): tire.py hands over the two MuJoCo functions it calls with lk_tire_bind,
 * from the libmujoco that the mujoco package has loaded, after comparing lk_tire_build_info
 * (MuJoCo header version and table layout of this build) and lk_tire_source_sha256 with
 * what it runs on.
 *
 * Road: the plane z = 0 of the world, normal n = (0, 0, 1).
 * Per wheel (body frame origin = wheel centre c, local y = spin axis a):
 *   e_x = unit(a x n)  wheel heading on the road,  e_y = n x e_x,
 *   r_dir = unit(n - (n.a) a)  upward radial direction in the wheel plane,
 *   contact point p = c - r_l r_dir with loaded radius r_l = c_z / r_dir_z,
 *   deflection d = r0 - r_l,  F_z = max(0, k_z d - c_z dc_z/dt / r_dir_z) (0 if d <= 0).
 *   Slip from the velocity of the wheel material point at p, v_p = v_c + w x (p - c):
 *   kappa = -(v_p . e_x) / V,  tan(alpha) = (v_p . e_y) / V,  V = max(|v_c . e_x|, v_min).
 *   Optional relaxation: d(tan a_r)/dt = V / sigma (tan a - tan a_r), integrated by
 *   backward Euler over the physics step h: tan a_r += g (tan a - tan a_r) / (1 + g),
 *   g = h V / sigma.
 *   Linear forces F_x0 = C_k kappa, F_y0 = -C_a tan a_r; the combined magnitude
 *   F_0 = |(F_x0, F_y0)| is passed through the law and split back in the direction of
 *   (F_x0, F_y0):
 *     linear:        F = F_0;
 *     Fiala:         F = mu F_z (1 - (1 - s)^3), s = F_0 / (3 mu F_z); mu F_z for s >= 1;
 *     Magic Formula: F = mu F_z sin(C atan(z - E (z - atan z))), z = F_0 / (C mu F_z)
 *                    (shape factor C, curvature factor E; B = C_alpha / (C D), D = mu F_z).
 *   All three have the slope C_alpha (C_kappa) at zero slip.
 *   The force F_x e_x + F_y e_y + F_z n acts on the wheel body at p (no aligning or
 *   overturning moment); it is added to qfrc_passive.
 *   Rolling resistance: the moment M = -f_r F_z r_l tanh(w_a r_l / v_roll) a about the
 *   spin axis (w_a = w . a, the spin in world axes; v_roll = LK_ROLL_SPEED fades the sign
 *   in below ~1 m/s of rolling speed); with the road's reaction through the tire it
 *   retards the car by f_r F_z.
 *
 * Aerodynamic drag (models carrying the numeric "lkbench_drag": site id, k = rho C_d A / 2):
 *   F = -k |v| v at the site (the centre of pressure), v its velocity relative to still
 *   air, on the body of the site.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first, as Python requires; only for the module's PyInit__tire */

#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

/* numeric "lkbench_tire": header, then LK_NPAR values per wheel */
enum { LK_NWHEEL, LK_LAW, LK_VMIN, LK_UDATA, LK_NHEAD };
enum {
  LK_BODY, LK_R0, LK_KZ, LK_CZ, LK_CALPHA, LK_CKAPPA, LK_MU, LK_SIGMA, LK_SHAPE, LK_CURV,
  LK_ROLL, LK_NPAR
};
/* numeric "lkbench_drag": site id, rho C_d A / 2 [kg/m] */
enum { LK_DRAG_SITE, LK_DRAG_K, LK_NDRAG };
#define LK_ROLL_SPEED 0.2 /* [m/s]: tanh(1 m/s / LK_ROLL_SPEED) = 0.9999 */
/* d->userdata from LK_UDATA on, LK_NOUT values per wheel */
enum { LK_FZ, LK_FX, LK_FY, LK_TANA, LK_KAPPA, LK_TANA_RELAXED, LK_RLOADED, LK_VX, LK_NOUT };
/* laws */
enum { LK_LAW_VERTICAL, LK_LAW_LINEAR, LK_LAW_FIALA, LK_LAW_MAGIC, LK_NLAW };

/* The MuJoCo functions used, set by lk_tire_bind (types taken from mujoco.h). */
static __typeof__(mj_objectVelocity)* lk_object_velocity;
static __typeof__(mj_applyFT)* lk_apply_ft;

/* Hand over the MuJoCo functions; tire.py calls it before installing the callback. */
void lk_tire_bind(__typeof__(mj_objectVelocity)* object_velocity,
                  __typeof__(mj_applyFT)* apply_ft) {
  lk_object_velocity = object_velocity;
  lk_apply_ft = apply_ft;
}

/* What this build assumes: MuJoCo header version, header and per-wheel sizes of the
 * numeric, per-wheel outputs in userdata, number of laws, size of the drag numeric. */
void lk_tire_build_info(int out[6]) {
  out[0] = mjVERSION_HEADER;
  out[1] = LK_NHEAD;
  out[2] = LK_NPAR;
  out[3] = LK_NOUT;
  out[4] = LK_NLAW;
  out[5] = LK_NDRAG;
}

/* SHA-256 (hex) of the tire.c this was built from, defined by setup.py. */
const char* lk_tire_source_sha256(void) { return LK_SOURCE_SHA256; }

/* Horizontal tire force (F_x, F_y) [N] of one tire for the given slips and load. */
void lk_tire_law(int law, double fz, double kappa, double tan_alpha, double c_alpha,
                 double c_kappa, double mu, double shape, double curvature, double out[2]) {
  double fx0 = c_kappa * kappa, fy0 = -c_alpha * tan_alpha;
  double f0 = sqrt(fx0 * fx0 + fy0 * fy0);
  double ratio = 1.0;
  out[0] = 0.0;
  out[1] = 0.0;
  if (law == LK_LAW_VERTICAL || fz <= 0.0 || f0 <= 0.0) {
    return;
  }
  if (law == LK_LAW_FIALA) {
    double s = f0 / (3.0 * mu * fz);
    ratio = s < 1.0 ? 1.0 - s + s * s / 3.0 : 1.0 / (3.0 * s);
  } else if (law == LK_LAW_MAGIC) {
    double z = f0 / (shape * mu * fz);
    double x = z - curvature * (z - atan(z));
    ratio = mu * fz * sin(shape * atan(x)) / f0;
  }
  out[0] = ratio * fx0;
  out[1] = ratio * fy0;
}

static int lk_find_numeric(const mjModel* m, const char* name) {
  for (int i = 0; i < m->nnumeric; i++) {
    if (strcmp(m->names + m->name_numericadr[i], name) == 0) {
      return i;
    }
  }
  return -1;
}

static void lk_cross(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

static double lk_dot(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void lk_normalize(double v[3]) {
  double n = sqrt(lk_dot(v, v));
  if (n > 0.0) {
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
  }
}

static void lk_wheel(const mjModel* m, mjData* d, const mjtNum* par, int law, double vmin,
                     mjtNum* out) {
  static const double up[3] = {0.0, 0.0, 1.0};
  int body = (int)par[LK_BODY];
  const mjtNum* c = d->xpos + 3 * body;
  const mjtNum* R = d->xmat + 9 * body;
  double axis[3] = {R[1], R[4], R[7]};
  double ex[3], ey[3], rdir[3], p[3], rel[3], wr[3], vp[3], vel[6], force[3], fh[2], mr[3];

  lk_cross(axis, up, ex);
  lk_normalize(ex);
  lk_cross(up, ex, ey);
  double na = axis[2];
  for (int k = 0; k < 3; k++) rdir[k] = up[k] - na * axis[k];
  lk_normalize(rdir);
  double rl = rdir[2] > 0.0 ? c[2] / rdir[2] : par[LK_R0];
  for (int k = 0; k < 3; k++) {
    p[k] = c[k] - rl * rdir[k];
    rel[k] = p[k] - c[k];
  }

  lk_object_velocity(m, d, mjOBJ_BODY, body, vel, 0);
  double* w = vel;
  double* vc = vel + 3;
  lk_cross(w, rel, wr);
  for (int k = 0; k < 3; k++) vp[k] = vc[k] + wr[k];

  double deflection = par[LK_R0] - rl;
  double fz = 0.0;
  if (deflection > 0.0) {
    fz = par[LK_KZ] * deflection - par[LK_CZ] * vc[2] / rdir[2];
    if (fz < 0.0) fz = 0.0;
  }

  double vx = lk_dot(vc, ex);
  double speed = fabs(vx) > vmin ? fabs(vx) : vmin;
  double kappa = -lk_dot(vp, ex) / speed;
  double tana = lk_dot(vp, ey) / speed;
  double tana_r = tana;
  if (par[LK_SIGMA] > 0.0) {
    /* backward Euler: the lag alone is stable at any step; the step the coupled wheel and
     * tire need is bounded by the multi-body plant (RELAXATION_TIMESTEP_S) */
    double gain = m->opt.timestep * speed / par[LK_SIGMA];
    tana_r = (out[LK_TANA_RELAXED] + gain * tana) / (1.0 + gain);
  }

  lk_tire_law(law, fz, kappa, tana_r, par[LK_CALPHA], par[LK_CKAPPA], par[LK_MU],
              par[LK_SHAPE], par[LK_CURV], fh);
  double roll = -par[LK_ROLL] * fz * rl * tanh(lk_dot(w, axis) * rl / LK_ROLL_SPEED);
  for (int k = 0; k < 3; k++) {
    force[k] = fh[0] * ex[k] + fh[1] * ey[k] + fz * up[k];
    mr[k] = roll * axis[k];
  }
  lk_apply_ft(m, d, force, mr, p, body, d->qfrc_passive);

  out[LK_FZ] = fz;
  out[LK_FX] = fh[0];
  out[LK_FY] = fh[1];
  out[LK_TANA] = tana;
  out[LK_KAPPA] = kappa;
  out[LK_TANA_RELAXED] = tana_r;
  out[LK_RLOADED] = rl;
  out[LK_VX] = vx;
}

/* Drag force of the numeric "lkbench_drag" (layout LK_DRAG_*), see the top. */
static void lk_drag(const mjModel* m, mjData* d, const mjtNum* par) {
  static const double zero[3] = {0.0, 0.0, 0.0};
  int site = (int)par[LK_DRAG_SITE];
  double vel[6], force[3];
  lk_object_velocity(m, d, mjOBJ_SITE, site, vel, 0);
  double speed = sqrt(lk_dot(vel + 3, vel + 3));
  for (int k = 0; k < 3; k++) force[k] = -par[LK_DRAG_K] * speed * vel[3 + k];
  lk_apply_ft(m, d, force, zero, d->site_xpos + 3 * site, m->site_bodyid[site],
              d->qfrc_passive);
}

/* The mjcb_passive callback. */
void lk_tire_passive(const mjModel* m, mjData* d) {
  int drag = lk_find_numeric(m, "lkbench_drag");
  if (drag >= 0) {
    lk_drag(m, d, m->numeric_data + m->numeric_adr[drag]);
  }
  int id = lk_find_numeric(m, "lkbench_tire");
  if (id < 0) {
    return;
  }
  const mjtNum* num = m->numeric_data + m->numeric_adr[id];
  int nwheel = (int)num[LK_NWHEEL];
  int law = (int)num[LK_LAW];
  int udata = (int)num[LK_UDATA];
  for (int i = 0; i < nwheel; i++) {
    lk_wheel(m, d, num + LK_NHEAD + LK_NPAR * i, law, num[LK_VMIN],
             d->userdata + udata + LK_NOUT * i);
  }
}

/* An importable module without methods: tire.py reaches the functions above through
 * ctypes, from the file the import system finds for lkbench.vehicle._tire. */
static struct PyModuleDef lk_module = {
  PyModuleDef_HEAD_INIT, "lkbench.vehicle._tire",
  "Tire force element of lkbench (C functions used through ctypes by tire.py).", -1, NULL,
};

PyMODINIT_FUNC PyInit__tire(void) { return PyModule_Create(&lk_module); }
