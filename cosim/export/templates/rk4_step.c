/* The model evaluations and the RK4 doStep integration shared by the FMI 2 CS and FMI 3 wrappers
 * (cosim/export/templates/fmi2_cs.c, fmi3.c), inserted at their RK4_STEP placeholder. Needs X(m), U(m),
 * P(m) (the state, input and parameter slices of the instance's values), NX, NW, NU_FREE, N_ROWS,
 * SAMPLES, SAMPLE_T0, SAMPLE_PERIOD, VR_STEP and DIM. */
static int eval_f(Instance* m, const double* x, double* xdot) {
  m->arg[0] = x; m->arg[1] = U(m); m->arg[2] = P(m);
  m->res[0] = xdot;
  return ${F_NAME}(m->arg, m->res, m->iw, m->w, 0);
}

static int eval_h(Instance* m) {
  m->arg[0] = X(m); m->arg[1] = U(m); m->arg[2] = P(m);
  m->res[0] = m->y;
  return ${H_NAME}(m->arg, m->res, m->iw, m->w, 0);
}

static void hold_samples(Instance* m, double t) {
  long k = (long)floor((t - SAMPLE_T0) / SAMPLE_PERIOD + 1e-9);
  if (NW == 0) return;
  if (k < 0) k = 0;
  if (k > N_ROWS - 1) k = N_ROWS - 1;
  memcpy(U(m) + NU_FREE, SAMPLES + k * NW, NW * sizeof(double));
}

static int rk4(Instance* m, double h) {
  double k1[DIM(NX)], k2[DIM(NX)], k3[DIM(NX)], k4[DIM(NX)], xt[DIM(NX)];
  double* x = X(m);
  long n = (long)ceil(h / m->s.v[VR_STEP] - 1e-9), k;  /* 1 <= n <= MAX_SUBSTEPS: checked by doStep */
  int i;
  double dt;
  if (n < 1) n = 1;
  dt = h / (double)n;
  for (k = 0; k < n && NX > 0; ++k) {
    if (eval_f(m, x, k1)) return 1;
    for (i = 0; i < NX; ++i) xt[i] = x[i] + dt / 2 * k1[i];
    if (eval_f(m, xt, k2)) return 1;
    for (i = 0; i < NX; ++i) xt[i] = x[i] + dt / 2 * k2[i];
    if (eval_f(m, xt, k3)) return 1;
    for (i = 0; i < NX; ++i) xt[i] = x[i] + dt * k3[i];
    if (eval_f(m, xt, k4)) return 1;
    for (i = 0; i < NX; ++i) x[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
  for (i = 0; i < NX; ++i) {
    if (!isfinite(x[i])) return 1;
  }
  return 0;
}
