#include "app/slim_command.h"

#include <chrono>
#include <filesystem>

#include "app/method_registry.h"
#include "core/atomic_file.h"
#include "volumes/registration.h"
#include "volumes/scenes.h"
#include "volumes/slim_file.h"

namespace isopoint {

int runSlimBuild(const SlimBuildSettings& s, std::ostream& out) {
  if (s.inputs.empty()) throw UsageError("slim build: give at least one INPUT");
  if (s.output.empty()) throw UsageError("slim build: give the model's file with -o model.slim");
  if (std::filesystem::path(s.output).extension() != ".slim") throw UsageError(s.output + ": the model's file must end in .slim");
  requireWritableTarget(s.output);
  std::map<std::string, RigidTransform> transforms;
  if (!s.registration.empty()) transforms = loadRegistration(s.registration);
  const auto t0 = std::chrono::steady_clock::now();
  PointCloud merged;
  for (const std::string& input : s.inputs) {
    RenderSettings r = s.render;
    r.input = input;
    r.method = "slim";
    LoadOptions load = r.load;
    load.bytesPerVoxel = renderBytesPerVoxel(r);
    RenderRun run;
    std::unique_ptr<PreparedScene> prepared = prepareScene(loadScene(input, load, renderBytesPerPoint(r)), r, run);
    PointCloud points = slimInputPoints(*prepared, run, input);  // the path --method slim takes
    for (const std::string& n : run.notes) out << n << "\n";
    if (!s.registration.empty()) {
      const auto it = transforms.find(std::filesystem::path(input).filename().string());
      if (it == transforms.end())
        throw VolumeError(input, "has no bmesh line in " + s.registration + " (entries are matched by file name)");
      applyTransform(points, it->second);
    }
    out << input << ": " << points.size() << " oriented points\n";
    if (merged.size() == 0) {
      merged = std::move(points);  // one input: no second copy of its points
      merged.values = {};           // the fit reads positions and normals only
      merged.valueName.clear();
      continue;
    }
    merged.positions.insert(merged.positions.end(), points.positions.begin(), points.positions.end());
    merged.normals.insert(merged.normals.end(), points.normals.begin(), points.normals.end());
  }
  SlimModel model;
  SlimFitParams params = s.render.slim;
  params.slabs = slimSlabs(s.render, merged.size());
  try {
    model = buildSlim(merged, params);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error((s.inputs.size() == 1 ? s.inputs[0] : std::string("the inputs")) + ": no SLIM model: " + e.what());
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  writeSlim(model, s.output);
  out << "slim degree " << model.degree << ": " << model.size() << " surfels (" << model.leafCount() << " leaves) from "
      << merged.size() << " points in " << ms << " ms" << (params.slabs > 1 ? " (" + std::to_string(params.slabs) + " slabs)" : "")
      << " -> " << s.output << "\n";
  return 0;
}

int runSlimInfo(const std::string& path, std::uint64_t maxMemory, std::ostream& out) {
  const SlimFileInfo info = inspectSlim(path, maxMemory);
  out << "input        " << path << "\n";
  out << "format       SLIM model (.slim version " << info.version << ")\n";
  out << "degree       " << info.degree << "\n";
  out << "surfels      " << info.surfels << " (" << info.leaves << " leaves, " << info.levels << " levels"
      << (info.root >= 0 ? ", one root" : "") << ")\n";
  out << "t_err        " << info.tErr << " mm\n";
  out << "alpha        " << info.alpha << "\n";
  return 0;
}

}  // namespace isopoint
