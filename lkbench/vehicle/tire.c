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
 *   All three have the slope C_alpha (C_kappa) at zero slip and no aligning moment.
 *   PAC2002 (lk_pac2002, coefficients from a .tir file, ISO/TYDEX signs: PKY1 < 0):
 *     the Magic Formula of Pacejka (2002) for pure and combined slip at zero camber and
 *     no turn slip, with load dependence (dfz = (F_z - F_z0') / F_z0', F_z0' = FNOMIN LFZO),
 *     alpha* = tan(alpha):
 *     F_x0 = D_x sin(C_x atan(B_x k_x - E_x (B_x k_x - atan(B_x k_x)))) + S_Vx, k_x = kappa + S_Hx,
 *       D_x = (PDX1 + PDX2 dfz) LMUX F_z, K_x = F_z (PKX1 + PKX2 dfz) exp(PKX3 dfz) LKX;
 *     F_y0 likewise with K_y = PKY1 F_z0' sin(2 atan(F_z / (PKY2 F_z0'))) LKY;
 *     combined: F_x = G_xa F_x0, F_y = G_yk F_y0 + S_Vyk (cosine weighting functions);
 *     M_z = -t F_y' + M_zr + s F_x, pneumatic trail t and residual torque M_zr at the
 *     equivalent slips alpha_eq = sign(alpha) sqrt(alpha^2 + (K_x / K_y)^2 kappa^2);
 *     relaxation (when LK_SIGMA > 0) with sigma = PTY1 sin(2 atan(F_z / (PTY2 F_z0'))) R0
 *     LFZO LSGAL at the current load. Every shape E is limited to <= 1. docs/model.md.
 *   The force F_x e_x + F_y e_y + F_z n acts on the wheel body at p, the aligning moment
 *   M_z n about the road normal (the spin hinge passes it to the knuckle); both are added
 *   to qfrc_passive.
 *   Rolling resistance (every law; PAC2002's own QSY terms are not read): the moment
 *   M = -f_r F_z r_l tanh(w_a r_l / v_roll) a about the spin axis (w_a = w . a, the spin
 *   in world axes; v_roll = LK_ROLL_SPEED fades the sign in below ~1 m/s of rolling
 *   speed); with the road's reaction through the tire it retards the car by f_r F_z.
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

#define LK_PI 3.14159265358979323846

/* numeric "lkbench_tire": header, then LK_NPAR values per wheel */
enum { LK_NWHEEL, LK_LAW, LK_VMIN, LK_UDATA, LK_NHEAD };
/* PAC2002 coefficients, in the order of tire.py's PAC_KEYS (names as in the .tir file) */
enum {
  LK_FNOMIN, LK_LFZO, LK_LCX, LK_LMUX, LK_LEX, LK_LKX, LK_LHX, LK_LVX, LK_LCY, LK_LMUY,
  LK_LEY, LK_LKY, LK_LHY, LK_LVY, LK_LTR, LK_LRES, LK_LXAL, LK_LYKA, LK_LVYKA, LK_LS,
  LK_LSGAL,
  LK_PCX1, LK_PDX1, LK_PDX2, LK_PEX1, LK_PEX2, LK_PEX3, LK_PEX4, LK_PKX1, LK_PKX2, LK_PKX3,
  LK_PHX1, LK_PHX2, LK_PVX1, LK_PVX2, LK_RBX1, LK_RBX2, LK_RCX1, LK_REX1, LK_REX2, LK_RHX1,
  LK_PCY1, LK_PDY1, LK_PDY2, LK_PEY1, LK_PEY2, LK_PEY3, LK_PKY1, LK_PKY2, LK_PHY1, LK_PHY2,
  LK_PVY1, LK_PVY2, LK_RBY1, LK_RBY2, LK_RBY3, LK_RCY1, LK_REY1, LK_REY2, LK_RHY1, LK_RHY2,
  LK_RVY1, LK_RVY2, LK_RVY4, LK_RVY5, LK_RVY6, LK_PTY1, LK_PTY2,
  LK_QBZ1, LK_QBZ2, LK_QBZ3, LK_QBZ9, LK_QBZ10, LK_QCZ1, LK_QDZ1, LK_QDZ2, LK_QDZ6, LK_QDZ7,
  LK_QEZ1, LK_QEZ2, LK_QEZ3, LK_QEZ4, LK_QHZ1, LK_QHZ2, LK_SSZ1, LK_SSZ2,
  LK_NPAC
};
/* per wheel: simple-law parameters and the rolling resistance, then the PAC2002
 * coefficients (zeros for the other laws) */
enum {
  LK_BODY, LK_R0, LK_KZ, LK_CZ, LK_CALPHA, LK_CKAPPA, LK_MU, LK_SIGMA, LK_SHAPE, LK_CURV,
  LK_ROLL, LK_PAC, LK_NPAR = LK_PAC + LK_NPAC
};
/* numeric "lkbench_drag": site id, rho C_d A / 2 [kg/m] */
enum { LK_DRAG_SITE, LK_DRAG_K, LK_NDRAG };
#define LK_ROLL_SPEED 0.2 /* [m/s]: tanh(1 m/s / LK_ROLL_SPEED) = 0.9999 */
/* d->userdata from LK_UDATA on, LK_NOUT values per wheel */
enum {
  LK_FZ, LK_FX, LK_FY, LK_TANA, LK_KAPPA, LK_TANA_RELAXED, LK_RLOADED, LK_VX, LK_MZ, LK_NOUT
};
/* laws */
enum { LK_LAW_VERTICAL, LK_LAW_LINEAR, LK_LAW_FIALA, LK_LAW_MAGIC, LK_LAW_PAC2002, LK_NLAW };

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
 * numeric, per-wheel outputs in userdata, number of laws and of PAC2002 coefficients,
 * size of the drag numeric. */
void lk_tire_build_info(int out[7]) {
  out[0] = mjVERSION_HEADER;
  out[1] = LK_NHEAD;
  out[2] = LK_NPAR;
  out[3] = LK_NOUT;
  out[4] = LK_NLAW;
  out[5] = LK_NPAC;
  out[6] = LK_NDRAG;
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

/* The Magic Formula sin(C atan(B x - E (B x - atan(B x)))) and its cosine twin. */
static double lk_mf_sin(double b, double c, double e, double x) {
  double bx = b * x;
  return sin(c * atan(bx - e * (bx - atan(bx))));
}

static double lk_mf_cos(double b, double c, double e, double x) {
  double bx = b * x;
  return cos(c * atan(bx - e * (bx - atan(bx))));
}

static double lk_sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

static double lk_shape_limit(double e) { return e < 1.0 ? e : 1.0; }

/* F_z0' = FNOMIN LFZO [N] and the normalized load change dfz of PAC2002. */
static double lk_pac_dfz(const double* q, double fz) {
  double fz0 = q[LK_FNOMIN] * q[LK_LFZO];
  return (fz - fz0) / fz0;
}

/* Cornering stiffness K_y = dF_y0/d tan(alpha) at zero slip [N/rad] (negative, ISO). */
static double lk_pac_ky(const double* q, double fz) {
  double fz0 = q[LK_FNOMIN] * q[LK_LFZO];
  return q[LK_PKY1] * fz0 * sin(2.0 * atan(fz / (q[LK_PKY2] * fz0))) * q[LK_LKY];
}

/* Lateral relaxation length sigma_alpha [m] of PAC2002 at load fz [N]. */
static double lk_pac_sigma(const double* q, double fz, double r0) {
  double fz0 = q[LK_FNOMIN] * q[LK_LFZO];
  return q[LK_PTY1] * sin(2.0 * atan(fz / (q[LK_PTY2] * fz0))) * r0 * q[LK_LFZO] *
         q[LK_LSGAL];
}

/* PAC2002 at zero camber: (F_x, F_y, M_z) [N, N, N m] of one tire at load fz [N], slip
 * ratio kappa and tan(slip angle), ISO/TYDEX signs (module comment). r0 [m] unloaded
 * radius. Returns zeros for fz <= 0. */
void lk_pac2002(const double* q, double r0, double fz, double kappa, double tan_alpha,
                double out[3]) {
  out[0] = out[1] = out[2] = 0.0;
  if (fz <= 0.0) {
    return;
  }
  double fz0 = q[LK_FNOMIN] * q[LK_LFZO];
  double dfz = lk_pac_dfz(q, fz);
  double alpha = tan_alpha;
  double cos_alpha = 1.0 / sqrt(1.0 + tan_alpha * tan_alpha);

  /* longitudinal, pure slip */
  double shx = (q[LK_PHX1] + q[LK_PHX2] * dfz) * q[LK_LHX];
  double kx = kappa + shx;
  double cx = q[LK_PCX1] * q[LK_LCX];
  double dx = (q[LK_PDX1] + q[LK_PDX2] * dfz) * q[LK_LMUX] * fz;
  double ex = lk_shape_limit((q[LK_PEX1] + q[LK_PEX2] * dfz + q[LK_PEX3] * dfz * dfz) *
                             (1.0 - q[LK_PEX4] * lk_sign(kx)) * q[LK_LEX]);
  double kxk = fz * (q[LK_PKX1] + q[LK_PKX2] * dfz) * exp(q[LK_PKX3] * dfz) * q[LK_LKX];
  double bx = kxk / (cx * dx);
  double svx = fz * (q[LK_PVX1] + q[LK_PVX2] * dfz) * q[LK_LVX] * q[LK_LMUX];
  double fx0 = dx * lk_mf_sin(bx, cx, ex, kx) + svx;

  /* lateral, pure slip */
  double shy = (q[LK_PHY1] + q[LK_PHY2] * dfz) * q[LK_LHY];
  double ay = alpha + shy;
  double cy = q[LK_PCY1] * q[LK_LCY];
  double muy = (q[LK_PDY1] + q[LK_PDY2] * dfz) * q[LK_LMUY];
  double dy = muy * fz;
  double ey = lk_shape_limit((q[LK_PEY1] + q[LK_PEY2] * dfz) *
                             (1.0 - q[LK_PEY3] * lk_sign(ay)) * q[LK_LEY]);
  double ky = lk_pac_ky(q, fz);
  double by = ky / (cy * dy);
  double svy = fz * (q[LK_PVY1] + q[LK_PVY2] * dfz) * q[LK_LVY] * q[LK_LMUY];
  double fy0 = dy * lk_mf_sin(by, cy, ey, ay) + svy;

  /* combined slip: weighting functions G_xa, G_yk */
  double shxa = q[LK_RHX1];
  double bxa = q[LK_RBX1] * cos(atan(q[LK_RBX2] * kappa)) * q[LK_LXAL];
  double cxa = q[LK_RCX1];
  double exa = lk_shape_limit(q[LK_REX1] + q[LK_REX2] * dfz);
  double gxa = lk_mf_cos(bxa, cxa, exa, alpha + shxa) / lk_mf_cos(bxa, cxa, exa, shxa);
  double fx = gxa * fx0;

  double shyk = q[LK_RHY1] + q[LK_RHY2] * dfz;
  double byk = q[LK_RBY1] * cos(atan(q[LK_RBY2] * (alpha - q[LK_RBY3]))) * q[LK_LYKA];
  double cyk = q[LK_RCY1];
  double eyk = lk_shape_limit(q[LK_REY1] + q[LK_REY2] * dfz);
  double gyk = lk_mf_cos(byk, cyk, eyk, kappa + shyk) / lk_mf_cos(byk, cyk, eyk, shyk);
  double dvyk = muy * fz * (q[LK_RVY1] + q[LK_RVY2] * dfz) * cos(atan(q[LK_RVY4] * alpha));
  double svyk = dvyk * sin(q[LK_RVY5] * atan(q[LK_RVY6] * kappa)) * q[LK_LVYKA];
  double fy = gyk * fy0 + svyk;

  /* aligning moment: pneumatic trail and residual torque at the equivalent slips */
  double sht = q[LK_QHZ1] + q[LK_QHZ2] * dfz;
  double at = alpha + sht;
  double bt = (q[LK_QBZ1] + q[LK_QBZ2] * dfz + q[LK_QBZ3] * dfz * dfz) * q[LK_LKY] /
              q[LK_LMUY];
  double ct = q[LK_QCZ1];
  double dt = fz * (q[LK_QDZ1] + q[LK_QDZ2] * dfz) * (r0 / fz0) * q[LK_LTR];
  double et = lk_shape_limit((q[LK_QEZ1] + q[LK_QEZ2] * dfz + q[LK_QEZ3] * dfz * dfz) *
                             (1.0 + q[LK_QEZ4] * (2.0 / LK_PI) * atan(bt * ct * at)));
  double shf = shy + svy / ky;
  double ar = alpha + shf;
  double br = q[LK_QBZ9] * q[LK_LKY] / q[LK_LMUY] + q[LK_QBZ10] * by * cy;
  double dr = fz * (q[LK_QDZ6] + q[LK_QDZ7] * dfz) * q[LK_LRES] * r0 * q[LK_LMUY];
  double ratio = kxk / ky;
  double kk = ratio * ratio * kappa * kappa;
  double at_eq = lk_sign(at) * sqrt(at * at + kk);
  double ar_eq = lk_sign(ar) * sqrt(ar * ar + kk);
  double trail = dt * lk_mf_cos(bt, ct, et, at_eq) * cos_alpha;
  double mzr = dr * cos(atan(br * ar_eq)) * cos_alpha;
  double s = (q[LK_SSZ1] + q[LK_SSZ2] * fy / fz0) * r0 * q[LK_LS];
  out[0] = fx;
  out[1] = fy;
  out[2] = -trail * (fy - svyk) + mzr + s * fx;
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
  double ex[3], ey[3], rdir[3], p[3], rel[3], wr[3], vp[3], vel[6], force[3], torque[3];
  double fh[2];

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
  const double* pac = par + LK_PAC;
  double sigma = par[LK_SIGMA];
  if (law == LK_LAW_PAC2002 && sigma > 0.0) {
    sigma = lk_pac_sigma(pac, fz, par[LK_R0]);
  }
  if (sigma > 0.0) {
    /* backward Euler: the lag alone is stable at any step; the step the coupled wheel and
     * tire need is bounded by the multi-body plant (RELAXATION_TIMESTEP_S) */
    double gain = m->opt.timestep * speed / sigma;
    tana_r = (out[LK_TANA_RELAXED] + gain * tana) / (1.0 + gain);
  }

  double mz = 0.0;
  if (law == LK_LAW_PAC2002) {
    double fm[3];
    lk_pac2002(pac, par[LK_R0], fz, kappa, tana_r, fm);
    fh[0] = fm[0];
    fh[1] = fm[1];
    mz = fm[2];
  } else {
    lk_tire_law(law, fz, kappa, tana_r, par[LK_CALPHA], par[LK_CKAPPA], par[LK_MU],
                par[LK_SHAPE], par[LK_CURV], fh);
  }
  double roll = -par[LK_ROLL] * fz * rl * tanh(lk_dot(w, axis) * rl / LK_ROLL_SPEED);
  for (int k = 0; k < 3; k++) {
    force[k] = fh[0] * ex[k] + fh[1] * ey[k] + fz * up[k];
    torque[k] = mz * up[k] + roll * axis[k];
  }
  lk_apply_ft(m, d, force, torque, p, body, d->qfrc_passive);

  out[LK_FZ] = fz;
  out[LK_FX] = fh[0];
  out[LK_FY] = fh[1];
  out[LK_TANA] = tana;
  out[LK_KAPPA] = kappa;
  out[LK_TANA_RELAXED] = tana_r;
  out[LK_RLOADED] = rl;
  out[LK_VX] = vx;
  out[LK_MZ] = mz;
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
