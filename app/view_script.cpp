#include "app/view_script.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "app/method_registry.h"
#include "app/options.h"

namespace isopoint {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

double finiteNumber(const std::string& text) {
  std::size_t used = 0;
  double v = std::stod(text, &used);
  if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument("not a finite number: '" + text + "'");
  return v;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::vector<ViewAction> parseViewScript(const std::string& text, const std::string& fileName) {
  std::vector<ViewAction> actions;
  std::istringstream in(text);
  std::string raw;
  CameraSpec camera;  // camera actions change only the keys they name
  camera.fitDistance = true;  // until a distance is named: the viewer's framing
  for (int lineNo = 1; std::getline(in, raw); ++lineNo) {
    // '#' starts a comment at the line's start or after a space ("colour=#e0b090" is a value).
    std::size_t hash = raw.find('#');
    while (hash != std::string::npos && hash > 0 && raw[hash - 1] != ' ' && raw[hash - 1] != '\t') hash = raw.find('#', hash + 1);
    std::string line = trim(raw.substr(0, hash));
    if (line.empty()) continue;
    std::size_t space = line.find_first_of(" \t");
    std::string verb = line.substr(0, space), arg = space == std::string::npos ? "" : trim(line.substr(space));
    ViewAction a{};
    a.line = lineNo;
    try {
      auto needArg = [&](bool wanted) {
        if (wanted && arg.empty()) throw std::invalid_argument("'" + verb + "' needs an argument");
        if (!wanted && !arg.empty()) throw std::invalid_argument("'" + verb + "' takes no argument");
      };
      if (verb == "camera") {
        needArg(true);
        parseCamera(arg, camera);
        a.kind = ViewAction::Kind::Camera;
        a.camera = camera;
        a.cameraText = arg;
      } else if (verb == "iso" || verb == "gradient") {
        needArg(true);
        a.kind = verb == "iso" ? ViewAction::Kind::Iso : ViewAction::Kind::Gradient;
        a.value = finiteNumber(arg);
      } else if (verb == "surface") {
        needArg(true);
        if (arg == "clear") {
          a.kind = ViewAction::Kind::ClearSurfaces;
        } else {
          a.kind = ViewAction::Kind::Surface;
          a.surface = parseSurface(arg);
        }
      } else if (verb == "method") {
        needArg(true);
        const std::vector<std::string> names = methodNames();
        if (std::find(names.begin(), names.end(), arg) == names.end())
          throw std::invalid_argument("unknown method '" + arg + "' (" + joined(names) + ")");
        a.kind = ViewAction::Kind::Method;
        a.text = arg;
      } else if (verb == "size") {
        needArg(true);
        glm::ivec2 size = parseSize(arg);
        a.kind = ViewAction::Kind::Size;
        a.width = size.x;
        a.height = size.y;
      } else if (verb == "wait" || verb == "quit") {
        needArg(false);
        a.kind = verb == "wait" ? ViewAction::Kind::Wait : ViewAction::Kind::Quit;
      } else if (verb == "screenshot" || verb == "capture") {
        needArg(true);
        a.kind = verb == "screenshot" ? ViewAction::Kind::Screenshot : ViewAction::Kind::Capture;
        a.text = arg;
      } else {
        throw std::invalid_argument("unknown action '" + verb +
                                    "' (camera, iso, gradient, surface, method, size, wait, screenshot, capture, quit)");
      }
    } catch (const std::exception& e) {
      throw std::invalid_argument(fileName + ":" + std::to_string(lineNo) + ": " + e.what());
    }
    actions.push_back(a);
  }
  return actions;
}

std::vector<ViewAction> loadViewScript(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot read the script");
  std::ostringstream text;
  text << f.rdbuf();
  return parseViewScript(text.str(), path);
}

ScriptRunner::ScriptRunner(std::vector<ViewAction> actions, std::string fileName)
    : actions_(std::move(actions)), fileName_(std::move(fileName)) {}

void ScriptRunner::step(ScriptTarget& target) {
  while (!done()) {
    const ViewAction& action = actions_[next_];
    try {
      if (!run(action, target)) return;
    } catch (const std::exception& e) {
      failure_ = fileName_ + ":" + std::to_string(action.line) + ": " + e.what();
      stopped_ = true;
      target.quit();
      return;
    }
    ++next_;
  }
  if (!actions_.empty()) target.quit();  // a script is a whole session
}

bool ScriptRunner::run(const ViewAction& a, ScriptTarget& target) {
  using K = ViewAction::Kind;
  switch (a.kind) {
    case K::Wait:
      return target.frameRefined();
    case K::Screenshot:
      if (!target.frameRefined()) return false;
      target.screenshot(a.text);
      return true;
    case K::Capture:
      if (!captureRequested_) {
        if (!target.frameRefined()) return false;
        target.captureWindow(a.text);
        captureRequested_ = true;
        return false;
      }
      if (target.capturePending()) return false;
      captureRequested_ = false;
      return true;
    case K::Size: {
      if (!sizeRequested_) {
        target.requestWindowSize(a.width, a.height);
        sizeRequested_ = true;
        sizeRequestedAt_ = std::chrono::steady_clock::now();
        return false;
      }
      const bool arrived = target.windowSize() == glm::ivec2(a.width, a.height);
      if (!arrived && std::chrono::steady_clock::now() - sizeRequestedAt_ < kWindowManagerPatience) return false;
      sizeRequested_ = false;
      target.adoptWindowSize();
      return true;
    }
    case K::Camera:
      target.setCamera(a.camera);
      return true;
    case K::Iso:
      target.setIso(a.value);
      return true;
    case K::Gradient:
      target.setGradient(a.value);
      return true;
    case K::Method:
      target.setMethod(a.text);
      return true;
    case K::Surface:
      target.addSurface(a.surface);
      return true;
    case K::ClearSurfaces:
      target.clearSurfaces();
      return true;
    case K::Quit:
      stopped_ = true;  // step() then ends the session as at the end of the script
      return true;
  }
  return true;
}

}  // namespace isopoint
