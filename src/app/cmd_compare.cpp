// `lucent compare`: one image against a reference, by the measures of bench translucency: the
// best exposure scale, the relative linear RMSE after it, the translucency cues, the silhouette's
// agreement; and a sheet of both beside the error map. Images from other renderers (Cycles via
// scripts/cycles_reference.py) are measured the same way as Lucent's own.
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/contact_sheet.h"
#include "core/atomic_file.h"
#include "io/image_io.h"
#include "pathtrace/compare.h"

namespace lucent::cli {

namespace {

Result<Image> read_rgba(const std::string& path) {
  Result<Image> r = read_image(path);
  if (!r) return r.error();
  if (r->channels != 4)
    return Error::bad_input(path + ": " + std::to_string(r->channels) +
                            " channels; an RGBA image is needed (alpha = the object's coverage)");
  for (float v : r->pixels)
    if (!std::isfinite(v)) return Error::bad_input(path + ": holds a value that is not finite");
  return r;
}

}  // namespace

int run_compare(const Args& args) {
  Result<Image> ref = read_rgba(args.positional[0]);
  if (!ref) return report(ref.error());
  Result<Image> img = read_rgba(args.positional[1]);
  if (!img) return report(img.error());
  if (ref->width != img->width || ref->height != img->height)
    return report(Error::bad_input(args.positional[1] + ": " + std::to_string(img->width) + "x" +
                                   std::to_string(img->height) + ", the reference " + args.positional[0] + " is " +
                                   std::to_string(ref->width) + "x" + std::to_string(ref->height)));
  Result<pathtrace::Comparison> c = pathtrace::compare_images(*ref, *img);
  if (!c) return report(Error::bad_input(args.positional[0] + ": " + c.error().message));
  const double iou = c->silhouette_iou;
  std::printf("scale %.6g  relative RMSE %.6g  RMSE %.6g  display RMSE %.6g  Michelson %.4f / %.4f  SPI %.4f  edge %.4f  "
              "silhouette IoU %.4f\n",
              c->scale, c->relative_rmse, c->rmse, c->display_rmse, c->michelson_reference, c->michelson_approx,
              c->shading_pattern_index, c->edge_rmse, iou);
  if (auto sheet = args.value("sheet")) {
    const float exposure = float(std::log2(pathtrace::reference_exposure(*ref)));
    const int w = ref->width, h = ref->height;
    Image s(3 * w, h, 3, 0.0f);
    paste(s, scaled_display(*ref, 1.0, exposure), 0, 0);
    paste(s, scaled_display(*img, c->scale, exposure), w, 0);
    paste(s, pathtrace::error_map(*ref, *img, c->scale), 2 * w, 0);
    if (Status st = write_image(*sheet, s); !st) return report(st.error());
  }
  if (auto js = args.value("json")) {
    nlohmann::json j = {{"reference", args.positional[0]},   {"image", args.positional[1]},
                        {"scale", c->scale},                 {"relative_rmse", c->relative_rmse},
                        {"rmse", c->rmse},                   {"michelson_reference", c->michelson_reference},
                        {"michelson_image", c->michelson_approx}, {"shading_pattern_index", c->shading_pattern_index},
                        {"edge_rmse", c->edge_rmse},         {"silhouette_iou", iou},
                        {"display_rmse", c->display_rmse},   {"unscaled_relative_rmse", c->unscaled_relative_rmse}};
    if (Status st = write_text_file(*js, j.dump(2) + "\n"); !st) return report(st.error());
  }
  return kOk;
}

}  // namespace lucent::cli
