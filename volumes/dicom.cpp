// A DICOM series: a folder of single-frame CT/MR images read through GDCM (Debian's libgdcm-dev,
// which decodes the compressed transfer syntaxes too). Headers are scanned first (series, position,
// orientation, sizes, rescale), slices sorted by position along the slice normal, not by file name,
// and the slice spacing taken from the positions; pixels are read one slice at a time.
//
// GDCM trusts its input: a corrupt file can make it assert, crash or allocate gigabytes. So GDCM
// parses only inside a worker process (volumes/isolated_reader.h): the parent lists the folder,
// the worker scans every header, works out the series and reads the pixels of each slice asked for.
#include <gdcmImageReader.h>
#include <gdcmTrace.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTag.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "volumes/input_file.h"
#include "volumes/formats.h"
#include "volumes/isolated_reader.h"
#include "volumes/reader_worker.h"
#include "volumes/worker_protocol.h"

namespace isopoint {

namespace {

constexpr std::uint64_t kMiB = std::uint64_t(1) << 20;

struct SliceInfo {
  std::string file;
  std::string series;
  glm::dvec3 position{0.0};
  glm::dvec3 row{1, 0, 0}, column{0, 1, 0};
  glm::dvec2 pixelSpacing{1.0};  // (between rows, between columns)
  int rows = 0, columns = 0, samples = 1, frames = 1;
  double slope = 1.0, intercept = 0.0, thickness = 0.0;
  bool hasPosition = false;
  int bitsAllocated = 16;
  bool encapsulated = false;          // compressed transfer syntax: the decoder checks the data
  std::uint64_t pixelBytesPresent = 0;  // bytes after the pixel data element's header
};

std::vector<double> numbersOf(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, '\\')) {
    char* end = nullptr;
    double v = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || !std::isfinite(v)) return {};
    out.push_back(v);
  }
  return out;
}

// Whether a file carries the DICOM file preamble ("DICM" after 128 bytes): one that does and that
// GDCM cannot parse is a corrupt slice, an error; one that does not is some other file, skipped.
bool hasDicomPreamble(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[132] = {};
  return in.read(head, sizeof head) && std::memcmp(head + 128, "DICM", 4) == 0;
}

// Reads the header of one file (up to the pixel data); false when it is not DICOM.
bool scanHeader(const std::string& path, SliceInfo& s, std::string& why) {
  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  // Skipping the pixel data leaves the stream at its first byte: what follows is what the file holds.
  std::set<gdcm::Tag> skip{gdcm::Tag(0x7fe0, 0x0010)};
  if (!reader.ReadUpToTag(gdcm::Tag(0x7fe0, 0x0010), skip)) return false;
  const std::uint64_t size = std::filesystem::file_size(path);
  const std::uint64_t at = reader.GetStreamCurrentPosition();
  s.pixelBytesPresent = size > at ? size - at : 0;
  s.encapsulated = reader.GetFile().GetHeader().GetDataSetTransferSyntax().IsEncapsulated();
  gdcm::StringFilter f;
  f.SetFile(reader.GetFile());
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  auto text = [&](std::uint16_t g, std::uint16_t e) {
    gdcm::Tag t(g, e);
    if (!ds.FindDataElement(t)) return std::string();
    std::string v = f.ToString(t);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\0')) v.pop_back();
    return v;
  };
  auto number = [&](std::uint16_t g, std::uint16_t e, double fallback) {
    std::vector<double> v = numbersOf(text(g, e));
    return v.empty() ? fallback : v[0];
  };
  s.file = path;
  s.series = text(0x0020, 0x000e);
  s.rows = int(number(0x0028, 0x0010, 0));
  s.columns = int(number(0x0028, 0x0011, 0));
  s.samples = int(number(0x0028, 0x0002, 1));
  s.frames = int(number(0x0028, 0x0008, 1));
  s.bitsAllocated = int(number(0x0028, 0x0100, 16));
  s.slope = number(0x0028, 0x1053, 1.0);
  s.intercept = number(0x0028, 0x1052, 0.0);
  s.thickness = number(0x0018, 0x0050, 0.0);
  if (s.slope == 0.0) s.slope = 1.0;
  std::vector<double> ipp = numbersOf(text(0x0020, 0x0032)), iop = numbersOf(text(0x0020, 0x0037)),
                      ps = numbersOf(text(0x0028, 0x0030));
  if (ipp.size() == 3) {
    s.position = {ipp[0], ipp[1], ipp[2]};
    s.hasPosition = true;
  }
  if (iop.size() == 6) {
    s.row = {iop[0], iop[1], iop[2]};
    s.column = {iop[3], iop[4], iop[5]};
  }
  if (ps.size() == 2) s.pixelSpacing = {ps[0], ps[1]};
  if (!ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0010)) && s.rows == 0) {
    why = "no image";
    return false;
  }
  return true;
}

// The pixels of one slice, as floats with its own rescale; `buffer` is reused from slice to slice.
void readPixels(const SliceInfo& s, glm::ivec3 dims, std::vector<std::uint8_t>& buffer, float* out) {
  gdcm::ImageReader reader;
  reader.SetFileName(s.file.c_str());
  if (!reader.Read()) throw VolumeError(s.file, "cannot read the DICOM pixel data");
  const gdcm::Image& image = reader.GetImage();
  if (int(image.GetDimension(0)) != dims.x || int(image.GetDimension(1)) != dims.y)
    throw VolumeError(s.file, "image size differs from the series' " + std::to_string(dims.x) + "x" + std::to_string(dims.y));
  const gdcm::PixelFormat pf = image.GetPixelFormat();
  if (pf.GetSamplesPerPixel() != 1) throw VolumeError(s.file, "colour DICOM images are not read (one sample per pixel needed)");
  SampleType type;
  switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::UINT8: type = SampleType::U8; break;
    case gdcm::PixelFormat::INT8: type = SampleType::I8; break;
    case gdcm::PixelFormat::UINT16: type = SampleType::U16; break;
    case gdcm::PixelFormat::INT16: type = SampleType::I16; break;
    case gdcm::PixelFormat::UINT32: type = SampleType::U32; break;
    case gdcm::PixelFormat::INT32: type = SampleType::I32; break;
    case gdcm::PixelFormat::FLOAT32: type = SampleType::F32; break;
    case gdcm::PixelFormat::FLOAT64: type = SampleType::F64; break;
    default:
      throw VolumeError(s.file, std::string("DICOM pixel format ") + pf.GetScalarTypeAsString() + " is not read");
  }
  const std::size_t count = std::size_t(dims.x) * std::size_t(dims.y);
  const std::size_t need = count * sampleSize(type);
  if (image.GetBufferLength() < need) throw VolumeError(s.file, "truncated DICOM pixel data");
  buffer.resize(image.GetBufferLength());
  if (!image.GetBuffer(reinterpret_cast<char*>(buffer.data()))) throw VolumeError(s.file, "cannot decode the DICOM pixel data");
  decodeSamplesInto(buffer.data(), count, type, false, out);  // GDCM hands out host byte order
  if (s.slope != 1.0 || s.intercept != 0.0)
    for (std::size_t i = 0; i < count; ++i) out[i] = float(s.slope * out[i] + s.intercept);
}

// Everything GDCM parses of a series folder: it runs in the worker only.
class DicomReader final : public TrustingReader {
 public:
  DicomReader(std::string folder, std::vector<std::string> files, std::string series, std::uint64_t largestFile)
      : folder_(std::move(folder)), files_(std::move(files)), series_(std::move(series)), largestFile_(largestFile) {}

  IsolatedHeader readHeader(WorkerLink& link) override;

  void readSlice(int k, float* out, WorkerLink& link) override {
    const SliceInfo& s = slices_.at(std::size_t(k));
    link.reading(s.file);
    readPixels(s, dims_, buffer_, out);
  }

 private:
  std::string folder_;
  std::vector<std::string> files_;
  std::string series_;
  std::uint64_t largestFile_;
  std::vector<SliceInfo> slices_;
  glm::ivec3 dims_{0};
  std::vector<std::uint8_t> buffer_;
};

// "a, b, c and 4 more"
std::string someNames(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < 5; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > 5) out += " and " + std::to_string(names.size() - 5) + " more";
  return out;
}

IsolatedHeader DicomReader::readHeader(WorkerLink& link) {
  const std::string& folder = folder_;
  const std::string& series = series_;
  std::map<std::string, std::vector<SliceInfo>> bySeries;
  std::vector<std::string> notDicom, notImages;
  for (const std::string& f : files_) {
    link.reading(f);
    SliceInfo s;
    std::string why;
    if (!scanHeader(f, s, why)) {
      // A slice is never dropped silently: a DICOM file GDCM cannot parse is an error.
      if (why.empty() && hasDicomPreamble(f)) throw VolumeError(f, "GDCM cannot parse this DICOM file (its header is corrupt or truncated)");
      (why.empty() ? notDicom : notImages).push_back(std::filesystem::path(f).filename().string());
      continue;
    }
    bySeries[s.series].push_back(s);
  }
  link.reading(folder);
  if (bySeries.empty())
    throw VolumeError(folder, "is a folder without DICOM images (" + std::to_string(files_.size()) + " files; a volume file or a DICOM series folder is needed)");
  std::vector<SliceInfo> slices;
  if (!series.empty()) {
    if (!bySeries.count(series)) throw VolumeError(folder, "has no DICOM series '" + series + "'");
    slices = bySeries[series];
  } else if (bySeries.size() > 1) {
    std::string list;
    for (const auto& [uid, s] : bySeries) list += (list.empty() ? "" : ", ") + uid + " (" + std::to_string(s.size()) + " slices)";
    throw VolumeError(folder, "holds " + std::to_string(bySeries.size()) + " DICOM series: " + list + "; choose one with --series UID");
  } else {
    slices = bySeries.begin()->second;
  }
  const SliceInfo& first = slices.front();
  for (const SliceInfo& s : slices) {
    if (s.frames > 1) throw VolumeError(s.file, "multi-frame DICOM (" + std::to_string(s.frames) + " frames) is not read; a series of single-frame images is");
    if (s.samples != 1) throw VolumeError(s.file, "colour DICOM images are not read (SamplesPerPixel " + std::to_string(s.samples) + ")");
    if (s.rows < 1 || s.columns < 1) throw VolumeError(s.file, "Rows and Columns must be positive");
    const std::uint64_t need = std::uint64_t(s.rows) * std::uint64_t(s.columns) * std::uint64_t(std::max(1, s.bitsAllocated / 8));
    if (!s.encapsulated && s.pixelBytesPresent < need)
      throw VolumeError(s.file, "truncated: the pixel data need " + std::to_string(need) + " bytes, the file holds " +
                                    std::to_string(s.pixelBytesPresent));
    if (s.rows != first.rows || s.columns != first.columns)
      throw VolumeError(s.file, "image size " + std::to_string(s.columns) + "x" + std::to_string(s.rows) + " differs from " +
                                    first.file + " (" + std::to_string(first.columns) + "x" + std::to_string(first.rows) + ")");
    if (!s.hasPosition && slices.size() > 1) throw VolumeError(s.file, "has no ImagePositionPatient: slices cannot be ordered");
    if (glm::length(s.row - first.row) > 1e-4 || glm::length(s.column - first.column) > 1e-4)
      throw VolumeError(s.file, "ImageOrientationPatient differs from the rest of the series");
    if (glm::length(s.pixelSpacing - first.pixelSpacing) > 1e-6)
      throw VolumeError(s.file, "PixelSpacing differs from the rest of the series");
  }
  if (!(first.pixelSpacing.x > 0 && first.pixelSpacing.y > 0)) throw VolumeError(first.file, "PixelSpacing must be positive");
  const double rowLen = glm::length(first.row), colLen = glm::length(first.column);
  if (!(rowLen > 0.5 && colLen > 0.5)) throw VolumeError(first.file, "ImageOrientationPatient is degenerate");
  const glm::dvec3 row = first.row / rowLen, column = first.column / colLen;
  const glm::dvec3 normal = glm::normalize(glm::cross(row, column));
  std::sort(slices.begin(), slices.end(),
            [&](const SliceInfo& a, const SliceInfo& b) { return glm::dot(a.position, normal) < glm::dot(b.position, normal); });

  IsolatedHeader ih;
  VolumeHeader& h = ih.header;
  h.format = "DICOM";
  h.encoding = std::to_string(slices.size()) + " files";
  h.dims = glm::ivec3(first.columns, first.rows, int(slices.size()));
  (void)checkedSampleBytes(folder, std::uint64_t(h.dims.x), std::uint64_t(h.dims.y), std::uint64_t(h.dims.z), 2);
  h.sampleType = "DICOM pixels";
  glm::dvec3 kDir = normal;
  double dz = first.thickness > 0 ? first.thickness : 1.0;
  if (slices.size() > 1) {
    std::vector<double> gaps;
    for (std::size_t i = 1; i < slices.size(); ++i) gaps.push_back(glm::dot(slices[i].position - slices[i - 1].position, normal));
    auto [mn, mx] = std::minmax_element(gaps.begin(), gaps.end());
    if (*mn < 1e-4) {
      std::size_t i = std::size_t(mn - gaps.begin());
      throw VolumeError(slices[i + 1].file, "lies at the same position as " + slices[i].file + " (duplicate slice, or two series mixed)");
    }
    const glm::dvec3 span = slices.back().position - slices.front().position;
    dz = glm::length(span) / double(slices.size() - 1);
    if (*mx - *mn > 0.01 * dz + 1e-3)
      throw VolumeError(folder, "slice spacing is not uniform (gaps from " + std::to_string(*mn) + " to " + std::to_string(*mx) +
                                    " mm along the normal; missing slices?): isopoint needs a regular grid");
    kDir = span / glm::length(span);
    if (glm::dot(kDir, normal) < 0.9999) h.notes.push_back("slices are sheared (gantry tilt): directions record it, the render does not");
  }
  h.spacing = glm::dvec3(first.pixelSpacing.y, first.pixelSpacing.x, dz);
  // DICOM patient coordinates are LPS; isopoint keeps RAS (NIfTI's convention).
  const glm::dvec3 toRas(-1, -1, 1);
  h.space = "RAS";
  h.origin = toRas * slices.front().position;
  h.directions = glm::dmat3(toRas * row, toRas * column, toRas * kDir);
  h.orientationSource = "ImageOrientationPatient and ImagePositionPatient";
  bool varying = false;
  for (const SliceInfo& s : slices) varying = varying || s.slope != first.slope || s.intercept != first.intercept;
  h.slope = first.slope;
  h.intercept = first.intercept;
  if (varying) h.notes.push_back("rescale slope/intercept vary by slice: each slice is scaled with its own");
  if (!notDicom.empty())
    h.notes.push_back(std::to_string(notDicom.size()) + " files in the folder are not DICOM and were skipped: " + someNames(notDicom));
  if (!notImages.empty())
    h.notes.push_back(std::to_string(notImages.size()) + " DICOM files in the folder hold no image and were skipped: " + someNames(notImages));
  // Reading a slice holds one file as GDCM parsed it (a few times its size), its decoded pixels
  // in GDCM's buffer and in ours, and the float slice.
  const std::uint64_t slicePixels = std::uint64_t(h.dims.x) * std::uint64_t(h.dims.y);
  ih.sampleBytes = 128 * kMiB + 4 * largestFile_ + 4 * 8 * slicePixels;
  ih.sampleCpuSeconds = 20 + 0.5 * double(slices.size());
  dims_ = h.dims;
  slices_ = std::move(slices);
  return ih;
}

}  // namespace

namespace worker {

std::unique_ptr<TrustingReader> makeDicomReader(const std::string& arguments) {
  Unpacker u(arguments);
  std::string folder = u.str();
  const std::uint64_t count = u.u64();
  if (count > arguments.size() / 8) throw std::runtime_error("the DICOM reader's file count exceeds its arguments");
  std::vector<std::string> files;
  files.reserve(std::size_t(count));
  for (std::uint64_t i = 0; i < count; ++i) files.push_back(u.str());
  std::string series = u.str();
  const std::uint64_t largest = u.u64();
  if (!u.done()) throw std::runtime_error("the DICOM reader's arguments run on");
  gdcm::Trace::WarningOff();  // in the reader program too: it reports its own errors
  gdcm::Trace::ErrorOff();
  return std::make_unique<DicomReader>(std::move(folder), std::move(files), std::move(series), largest);
}

}  // namespace worker

OpenedVolume openDicom(const std::string& folder, const std::string& series, std::uint64_t budget) {
  gdcm::Trace::WarningOff();  // GDCM prints to stderr by default; the reader reports its own errors
  gdcm::Trace::ErrorOff();
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  std::uint64_t largest = 0;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code sec;
    const fs::file_status st = e.status(sec);  // follows symbolic links; opens nothing
    if (fs::is_directory(st)) continue;        // a sub-folder is not a slice
    // GDCM would block on a FIFO (or never reach the end of a device): refused here, before any
    // open, naming it. A file swapped for one after this check meets the worker's stall deadline.
    largest = std::max<std::uint64_t>(largest, requireRegularFile(e.path().string()));
    files.push_back(e.path().string());
  }
  if (ec) throw VolumeError(folder, "cannot list the folder (" + ec.message() + ")");
  std::sort(files.begin(), files.end());
  IsolationSettings settings;
  settings.reader = "the DICOM reader (GDCM)";
  settings.budget = budget;
  // The header scan holds one file's data set (pixel data skipped) at a time: a few times the
  // largest file, plus GDCM's and the C++ runtime's own buffers.
  settings.headerBytes = 128 * kMiB + 8 * largest;
  settings.headerCpuSeconds = 20 + 0.02 * double(files.size());
  worker::Packer arguments;
  arguments.str(folder);
  arguments.u64(files.size());
  for (const std::string& f : files) arguments.str(f);
  arguments.str(series);
  arguments.u64(largest);
  return openIsolated(folder, settings, ReaderRequest{"dicom", arguments.bytes()});
}

}  // namespace isopoint
