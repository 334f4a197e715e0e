// Image files through OpenCV imgcodecs (PNG, TIFF, EXR). OpenCV stays private to
// this file: the public types are binpick's own Image<T>.
//
// OpenEXR: OpenCV 4.6 refuses EXR unless the environment variable
// OPENCV_IO_ENABLE_OPENEXR is set when its EXR codec is first used (it caches
// the value). Every entry point here calls EnableOpenExr() first, which sets it
// to 1 without overwriting a value the user set themselves (setenv(..., 0)),
// so a user can still disable EXR with OPENCV_IO_ENABLE_OPENEXR=0.
#include "io/image_io.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/bop.hpp"

namespace binpick::io {
namespace {

void EnableOpenExr() { ::setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0); }

std::string DescribeBitDepth(int cv_depth) {
  switch (cv_depth) {
    case CV_8U: return "8-bit";
    case CV_8S: return "8-bit signed";
    case CV_16U: return "16-bit";
    case CV_16S: return "16-bit signed";
    case CV_32S: return "32-bit integer";
    case CV_32F: return "32-bit float";
    case CV_64F: return "64-bit float";
    default: return "16-bit float";
  }
}

std::string DescribeChannels(int channels) {
  switch (channels) {
    case 1: return "gray";
    case 2: return "gray+alpha";
    case 3: return "RGB";
    case 4: return "RGBA";
    default: return std::to_string(channels) + "-channel";
  }
}

std::string DescribeMat(const cv::Mat& m) { return DescribeBitDepth(m.depth()) + " " + DescribeChannels(m.channels()); }

// Reads any image unchanged (bit depth and channels as stored). The file is
// read by us first so that a missing file and a corrupt one get different messages.
cv::Mat ReadUnchanged(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  if (bytes.empty()) throw InputError(path, "file is empty, expected an image");
  EnableOpenExr();
  cv::Mat m;
  try {
    const cv::Mat buffer(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
    m = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path, std::string("cannot decode image: ") + e.err);
  }
  if (m.empty() || m.cols <= 0 || m.rows <= 0)
    throw InputError(path, "not a readable PNG, TIFF or EXR image (corrupt or unsupported format)");
  return m;
}

// Encodes `m` in the format given by `ext` (".png", ".tif", ".exr") and writes it atomically.
void WriteEncoded(const std::string& path, const std::string& ext, const cv::Mat& m, const std::vector<int>& params = {}) {
  EnableOpenExr();
  std::vector<unsigned char> buf;
  bool ok = false;
  try {
    ok = cv::imencode(ext, m, buf, params);
  } catch (const cv::Exception& e) {
    throw InputError(path, std::string("cannot encode image: ") + e.err);
  }
  if (!ok || buf.empty()) throw InputError(path, "cannot encode image as " + ext);
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

template <typename T>
void CheckShape(const std::string& path, const Image<T>& image, const char* what) {
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() != std::size_t(image.width) * std::size_t(image.height)) {
    std::ostringstream os;
    os << "cannot write " << what << ": image is " << image.width << "x" << image.height << " with "
       << image.data.size() << " values";
    throw InputError(path, os.str());
  }
}

void CheckDepthScale(const std::string& path, double depth_scale) {
  if (!(std::isfinite(depth_scale) && depth_scale > 0)) {
    std::ostringstream os;
    os << "depth scale must be a positive number, got " << depth_scale;
    throw InputError(path, os.str());
  }
}

void RequireExtension(const std::string& path, std::initializer_list<const char*> allowed, const char* what) {
  const std::string ext = LowerExtension(path);
  for (const char* a : allowed)
    if (ext == a) return;
  std::string list;
  for (const char* a : allowed) list += std::string(list.empty() ? "." : " or .") + a;
  throw InputError(path, std::string(what) + " must be written to a " + list + " file");
}

// 0 for NaN, infinities below zero and negative values: "no measurement".
inline float ValidDepthOrZero(double z) { return (std::isfinite(z) && z > 0) ? float(z) : 0.0f; }

// Any-depth, any-channel image → single-channel 8-bit mask of "any channel nonzero".
cv::Mat NonzeroMask(const cv::Mat& m) {
  std::vector<cv::Mat> planes;
  cv::split(m, planes);
  cv::Mat any = cv::Mat::zeros(m.size(), CV_8U);
  for (const cv::Mat& p : planes) {
    cv::Mat nz;
    cv::compare(p, 0, nz, cv::CMP_NE);
    cv::bitwise_or(any, nz, any);
  }
  return any;  // 0 / 255
}

// Converts a 16-bit or 32-bit float single-channel Mat to depth in mm.
DepthImage DepthFromMat(const std::string& path, const cv::Mat& m, double depth_scale) {
  if (m.channels() != 1 || (m.depth() != CV_16U && m.depth() != CV_32F)) {
    const std::string expected = LowerExtension(path) == "png" ? "a 16-bit single-channel depth image"
                                                               : "a 16-bit or 32-bit float single-channel depth image";
    throw InputError(path, "expected " + expected + ", got " + DescribeMat(m));
  }
  DepthImage depth(m.cols, m.rows);
  for (int v = 0; v < m.rows; ++v) {
    float* out = depth.data.data() + std::size_t(v) * m.cols;
    if (m.depth() == CV_16U) {
      const auto* row = m.ptr<std::uint16_t>(v);
      for (int u = 0; u < m.cols; ++u) out[u] = float(double(row[u]) * depth_scale);
    } else {
      const auto* row = m.ptr<float>(v);
      for (int u = 0; u < m.cols; ++u) out[u] = ValidDepthOrZero(double(row[u]) * depth_scale);
    }
  }
  return depth;
}

}  // namespace

DepthImage ReadDepthImage(const std::string& path, double depth_scale) {
  CheckDepthScale(path, depth_scale);
  return DepthFromMat(path, ReadUnchanged(path), depth_scale);
}

void WriteDepthPng(const std::string& path, const DepthImage& depth, double depth_scale) {
  RequireExtension(path, {"png"}, "a 16-bit depth PNG");
  CheckDepthScale(path, depth_scale);
  CheckShape(path, depth, "depth PNG");
  cv::Mat m(depth.height, depth.width, CV_16U);
  for (int v = 0; v < depth.height; ++v) {
    auto* row = m.ptr<std::uint16_t>(v);
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (std::isnan(z) || z <= 0) {
        row[u] = 0;
        continue;
      }
      const double value = std::round(double(z) / depth_scale);
      if (!(value <= 65535.0)) {
        std::ostringstream os;
        os << "depth " << z << " mm at pixel (" << u << ", " << v << ") is " << value << " after dividing by depth scale "
           << depth_scale << ", above the 16-bit PNG limit 65535; use a larger depth scale or a float TIFF/EXR";
        throw InputError(path, os.str());
      }
      row[u] = std::uint16_t(value);
    }
  }
  WriteEncoded(path, ".png", m);
}

void WriteDepthFloat(const std::string& path, const DepthImage& depth) {
  RequireExtension(path, {"tif", "tiff", "exr"}, "a float depth image");
  CheckShape(path, depth, "float depth image");
  cv::Mat m(depth.height, depth.width, CV_32F);
  for (int v = 0; v < depth.height; ++v) {
    auto* row = m.ptr<float>(v);
    for (int u = 0; u < depth.width; ++u) row[u] = ValidDepthOrZero(depth.at(u, v));
  }
  const std::string ext = LowerExtension(path);
  if (ext == "exr")
    WriteEncoded(path, ".exr", m, {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT});
  else
    WriteEncoded(path, ".tiff", m);
}

GrayImage ReadGrayImage(const std::string& path) {
  cv::Mat m = ReadUnchanged(path);
  if (m.depth() != CV_8U || m.channels() == 2 || m.channels() > 4)
    throw InputError(path, "expected an 8-bit gray or colour image, got " + DescribeMat(m));
  if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
  GrayImage out(m.cols, m.rows);
  for (int v = 0; v < m.rows; ++v) std::copy_n(m.ptr<std::uint8_t>(v), m.cols, out.data.data() + std::size_t(v) * m.cols);
  return out;
}

void WriteGrayPng(const std::string& path, const GrayImage& image) {
  RequireExtension(path, {"png"}, "a gray PNG");
  CheckShape(path, image, "gray PNG");
  const cv::Mat m(image.height, image.width, CV_8U, const_cast<std::uint8_t*>(image.data.data()));
  WriteEncoded(path, ".png", m);
}

Mask ReadMask(const std::string& path) {
  const cv::Mat m = ReadUnchanged(path);
  if (m.depth() != CV_8U && m.depth() != CV_16U)
    throw InputError(path, "expected an 8-bit or 16-bit mask image, got " + DescribeMat(m));
  const cv::Mat any = NonzeroMask(m);
  Mask out(any.cols, any.rows);
  for (int v = 0; v < any.rows; ++v) std::copy_n(any.ptr<std::uint8_t>(v), any.cols, out.data.data() + std::size_t(v) * any.cols);
  return out;
}

void WriteMaskPng(const std::string& path, const Mask& mask) {
  RequireExtension(path, {"png"}, "a mask PNG");
  CheckShape(path, mask, "mask PNG");
  cv::Mat m(mask.height, mask.width, CV_8U);
  for (int v = 0; v < mask.height; ++v) {
    auto* row = m.ptr<std::uint8_t>(v);
    for (int u = 0; u < mask.width; ++u) row[u] = mask.at(u, v) ? 255 : 0;
  }
  WriteEncoded(path, ".png", m);
}

RgbImage ReadRgbImage(const std::string& path) {
  cv::Mat m = ReadUnchanged(path);
  if (m.depth() != CV_8U || m.channels() == 2 || m.channels() > 4)
    throw InputError(path, "expected an 8-bit gray or colour image, got " + DescribeMat(m));
  if (m.channels() == 1) cv::cvtColor(m, m, cv::COLOR_GRAY2RGB);
  else if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  else cv::cvtColor(m, m, cv::COLOR_BGRA2RGB);
  RgbImage out;
  out.width = m.cols;
  out.height = m.rows;
  out.data.resize(std::size_t(m.cols) * m.rows * 3);
  for (int v = 0; v < m.rows; ++v)
    std::copy_n(m.ptr<std::uint8_t>(v), std::size_t(m.cols) * 3, out.data.data() + std::size_t(v) * m.cols * 3);
  return out;
}

void WriteRgbPng(const std::string& path, const RgbImage& image) {
  RequireExtension(path, {"png"}, "an RGB PNG");
  if (image.width <= 0 || image.height <= 0 || image.data.size() != std::size_t(image.width) * image.height * 3) {
    std::ostringstream os;
    os << "cannot write RGB PNG: image is " << image.width << "x" << image.height << " with " << image.data.size()
       << " bytes (expected width*height*3)";
    throw InputError(path, os.str());
  }
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<unsigned char*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  WriteEncoded(path, ".png", bgr);
}

ImageFileInfo DescribeImageFile(const std::string& path, double depth_scale) {
  CheckDepthScale(path, depth_scale);
  const cv::Mat m = ReadUnchanged(path);
  ImageFileInfo info;
  info.width = m.cols;
  info.height = m.rows;
  info.channels = m.channels();
  info.bits = int(m.elemSize1() * 8);
  info.is_float = m.depth() == CV_32F || m.depth() == CV_64F || m.depth() == CV_16F;
  info.description = DescribeMat(m);
  info.is_depth = m.channels() == 1 && (m.depth() == CV_16U || m.depth() == CV_32F);
  if (info.is_depth) {
    const DepthImage depth = DepthFromMat(path, m, depth_scale);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const float z : depth.data) {
      if (!(z > 0)) continue;
      ++info.valid_depth_pixels;
      lo = std::min(lo, double(z));
      hi = std::max(hi, double(z));
    }
    if (info.valid_depth_pixels > 0) {
      info.min_depth_mm = lo;
      info.max_depth_mm = hi;
    }
  }
  return info;
}

}  // namespace binpick::io
