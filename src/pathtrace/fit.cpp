#include "pathtrace/fit.h"

#include <nlopt.h>

#include <chrono>
#include <cmath>

#include "pathtrace/compare.h"

namespace lucent::pathtrace {

namespace {

struct Param {
  float ward::Material::*field;
  double lo, hi;
};

struct Problem {
  const Image* reference;
  const RenderOutput* gbuffer;
  StimulusScene scene;
  std::vector<Param> params;
  int evaluations = 0;
};

void apply(const Problem& p, const double* x, ward::Material& m) {
  for (size_t i = 0; i < p.params.size(); ++i) m.*(p.params[i].field) = float(x[i]);
}

double objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free
  Problem& p = *static_cast<Problem*>(data);
  ++p.evaluations;
  StimulusScene sc = p.scene;
  apply(p, x, sc.material);
  const double e = scaled_error(*p.reference, shade_gbuffer(*p.gbuffer, sc)).relative_rmse;
  return std::isfinite(e) ? e : 1e30;
}

const char* reason(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stop value reached";
    case NLOPT_FTOL_REACHED: return "converged (relative change in error below 1e-6)";
    case NLOPT_XTOL_REACHED: return "converged (parameters changed below 1e-5)";
    case NLOPT_MAXEVAL_REACHED: return "evaluation budget spent";
    case NLOPT_MAXTIME_REACHED: return "time budget spent";
    default: return "failed";
  }
}

}  // namespace

Result<FitResult> fit_shader(const Image& reference, const RenderOutput& gbuffer, const StimulusScene& scene,
                             const FitOptions& o) {
  if (gbuffer.normal.empty() || gbuffer.normal.width != reference.width || gbuffer.normal.height != reference.height)
    return Error::bad_input("fit: the G-buffer and the reference differ in size");
  if (o.max_evaluations < 1) return Error::bad_input("fit: at least one evaluation is needed");
  const auto t0 = std::chrono::steady_clock::now();
  Problem p{&reference, &gbuffer, scene, {}, 0};
  using M = ward::Material;
  if (o.rho_d) p.params.push_back({&M::rho_d, 0.0, 1.0});
  if (o.rho_s) p.params.push_back({&M::rho_s, 0.0, 1.0});
  if (o.alpha) p.params.push_back({&M::alpha, 0.01, 1.0});
  if (o.absorption) p.params.push_back({&M::absorption, 0.0, 1.0});
  if (o.incident) p.params.push_back({&M::incident, 0.0, 4.0});
  if (o.ambient) p.params.push_back({&M::ambient, 0.0, 2.0});
  FitResult r;
  r.start = scene.material;
  std::vector<double> x, lo, hi;
  for (const Param& q : p.params) {
    x.push_back(std::clamp(double(scene.material.*(q.field)), q.lo, q.hi));
    lo.push_back(q.lo);
    hi.push_back(q.hi);
  }
  r.error_start = scaled_error(reference, shade_gbuffer(gbuffer, scene)).relative_rmse;
  if (!p.params.empty()) {
    nlopt_opt opt = nlopt_create(NLOPT_LN_BOBYQA, unsigned(p.params.size()));
    if (!opt) return Error::runtime("fit: NLopt could not create the optimiser");
    nlopt_set_lower_bounds(opt, lo.data());
    nlopt_set_upper_bounds(opt, hi.data());
    nlopt_set_min_objective(opt, objective, &p);
    nlopt_set_maxeval(opt, o.max_evaluations);
    nlopt_set_ftol_rel(opt, 1e-6);
    nlopt_set_xtol_rel(opt, 1e-5);
    std::vector<double> step;
    for (size_t i = 0; i < x.size(); ++i) step.push_back(0.1 * (hi[i] - lo[i]));
    nlopt_set_initial_step(opt, step.data());
    double f = 0;  // the optimiser's best error; recomputed below from the parameters it returns
    const nlopt_result res = nlopt_optimize(opt, x.data(), &f);
    nlopt_destroy(opt);
    r.stopped = reason(res);
    if (res < 0 && res != NLOPT_ROUNDOFF_LIMITED) return Error::runtime(std::string("fit: NLopt ") + r.stopped);
  }
  r.fitted = scene.material;
  apply(p, x.data(), r.fitted);
  StimulusScene sc = scene;
  sc.material = r.fitted;
  const ScaledError e = scaled_error(reference, shade_gbuffer(gbuffer, sc));
  r.error_fitted = e.relative_rmse;
  r.scale = e.scale;
  if (r.error_fitted > r.error_start) {  // never report a fit worse than where it started
    r.fitted = r.start;
    r.error_fitted = r.error_start;
    r.scale = scaled_error(reference, shade_gbuffer(gbuffer, scene)).scale;
  }
  r.evaluations = p.evaluations;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace lucent::pathtrace
