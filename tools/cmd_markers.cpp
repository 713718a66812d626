// `cubexr markers`: the six markers of a cube model at exact physical scale, to print and glue on
// the cube (tools/cmd_markers.hpp).
//
// One layout in millimetres (A4 portrait, origin top-left, y down) drawn two ways: a PDF written
// here as vector graphics (black cells as filled rectangles, the seed marker's dot as a Bezier
// circle, the face outlines as thin dashed cut lines, labels in Helvetica; 1 pt = 1/72 in), or a
// PNG rasterised at --dpi. Each face's label names the face, its marker id and the direction the
// marker's top edge must point on the cube (CONVENTIONS.md orientation table).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/vision/cube_model.hpp"
#include "core/vision/marker_image.hpp"
#include "core/vision/seed_marker.hpp"
#include "tools/command_failure.hpp"
#include "tools/commands.hpp"

namespace cubexr::tools {
namespace {

constexpr double kPageWidthMm = 210.0, kPageHeightMm = 297.0;  // A4 portrait
constexpr double kMarginMm = 12.0;
constexpr double kTitleMm = 12.0;   // title lines above the faces
constexpr double kLabelMm = 7.0;    // label below each face
constexpr double kGapMm = 8.0;      // between faces
constexpr double kRulerMm = 100.0;  // scale check printed at the bottom of each page
constexpr double kMmPerInch = 25.4;

struct MarkersOptions {
  std::string cube_path;
  std::string out_path;
  int dpi = 300;
};

struct Rect {
  double x = 0, y = 0, w = 0, h = 0;  // mm, top-left origin, y down
};

struct Text {
  double x = 0, y = 0;  // baseline start, mm
  double size_pt = 9;
  std::string text;
};

// What is on a page, in mm.
struct Page {
  std::vector<Rect> black;                 // filled black rectangles (marker cells)
  std::vector<std::array<Rect, 2>> bands;  // outer minus inner square, filled black (seed)
  struct Disc {
    double cx = 0, cy = 0, r = 0;
  };
  std::vector<Disc> discs;                   // filled black discs (seed orientation dot)
  std::vector<Rect> cut_lines;               // dashed outlines
  std::vector<std::array<double, 4>> lines;  // thin solid lines x0 y0 x1 y1 (ruler)
  std::vector<Text> texts;
  struct MarkerBox {
    Rect box;
    int id = -1;
  };
  std::vector<MarkerBox> markers;  // where each marker goes (the PNG rasterises these)
};

std::string axis_name(const Eigen::Vector3d& v) {
  static const char* names[3] = {"x", "y", "z"};
  Eigen::Index axis = 0;
  v.cwiseAbs().maxCoeff(&axis);
  return std::string(v[axis] > 0 ? "+" : "-") + names[axis];
}

// The marker of `face` with its top-left at (x, y), side `side` mm.
void add_marker(Page& page, const vision::CubeModel& model, const vision::CubeFace& face, double x,
                double y, double side) {
  const int cells = model.family.cells();
  const double cell = side / cells;
  page.markers.push_back({Rect{x, y, side, side}, face.marker_id});
  if (model.family.kind == vision::MarkerKind::kSeed) {
    namespace sm = vision::seed_marker;
    const double unit = side / sm::kCells;
    page.bands.push_back(
        {Rect{x, y, side, side},
         Rect{x + sm::kInnerMin * unit, y + sm::kInnerMin * unit,
              (sm::kInnerMax - sm::kInnerMin) * unit, (sm::kInnerMax - sm::kInnerMin) * unit}});
    page.discs.push_back(
        {x + sm::kDotCentre * unit, y + sm::kDotCentre * unit, sm::kDotRadius * unit});
    for (size_t bit = 0; bit < sm::kBitCentres.size(); ++bit) {
      if (((face.marker_id >> bit) & 1) == 0) continue;
      const auto& c = sm::kBitCentres[bit];
      page.black.push_back({x + (c[0] - sm::kBitHalf) * unit, y + (c[1] - sm::kBitHalf) * unit,
                            2 * sm::kBitHalf * unit, 2 * sm::kBitHalf * unit});
    }
    return;
  }
  // ArUco / AprilTag: one pixel per cell; runs of black cells in a row become one rectangle.
  const cv::Mat bits = vision::marker_image(model.family, face.marker_id, 1);
  for (int r = 0; r < cells; ++r) {
    int c = 0;
    while (c < cells) {
      if (bits.at<uchar>(r, c) >= 128) {
        ++c;
        continue;
      }
      const int start = c;
      while (c < cells && bits.at<uchar>(r, c) < 128) ++c;
      page.black.push_back({x + start * cell, y + r * cell, (c - start) * cell, cell});
    }
  }
}

std::string format_mm(double mm) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", mm);
  return buf;
}

// The pages: faces in a grid, as many per page as fit.
std::vector<Page> layout(const vision::CubeModel& model) {
  const double edge = model.edge_m * 1e3, side = model.marker_size_m * 1e3;
  const int cols = static_cast<int>((kPageWidthMm - 2 * kMarginMm + kGapMm) / (edge + kGapMm));
  const int rows = static_cast<int>((kPageHeightMm - 2 * kMarginMm - kTitleMm - kLabelMm + kGapMm) /
                                    (edge + kLabelMm + kGapMm));
  if (cols < 1 || rows < 1) {
    fail("a cube edge of " + format_mm(edge) + " mm does not fit on an A4 page");
  }
  const int per_page = cols * rows;
  const int used_cols = std::min(cols, 6);
  const double x0 = 0.5 * (kPageWidthMm - (used_cols * edge + (used_cols - 1) * kGapMm));
  std::vector<Page> pages;
  for (size_t i = 0; i < model.faces.size(); ++i) {
    const int slot = static_cast<int>(i) % per_page;
    if (slot == 0) {
      Page page;
      page.texts.push_back({kMarginMm, kMarginMm + 4, 11,
                            model.name + "  -  " + model.family.spec() + ", cube edge " +
                                format_mm(edge) + " mm, marker " + format_mm(side) + " mm"});
      page.texts.push_back({kMarginMm, kMarginMm + 9, 8,
                            "Print at 100 % (no scaling); the ruler below must measure " +
                                format_mm(kRulerMm) + " mm. Cut along the dashed lines."});
      const double ry = kPageHeightMm - kMarginMm;
      page.lines.push_back({kMarginMm, ry, kMarginMm + kRulerMm, ry});
      for (int tick = 0; tick <= 10; ++tick) {
        const double tx = kMarginMm + tick * kRulerMm / 10;
        page.lines.push_back({tx, ry, tx, ry - (tick % 5 == 0 ? 3.0 : 1.5)});
      }
      page.texts.push_back({kMarginMm + kRulerMm + 3, ry, 8, format_mm(kRulerMm) + " mm"});
      pages.push_back(page);
    }
    Page& page = pages.back();
    const vision::CubeFace& face = model.faces[i];
    const double fx = x0 + (slot % cols) * (edge + kGapMm);
    const double fy = kMarginMm + kTitleMm + (slot / cols) * (edge + kLabelMm + kGapMm);
    page.cut_lines.push_back({fx, fy, edge, edge});
    add_marker(page, model, face, fx + 0.5 * (edge - side), fy + 0.5 * (edge - side), side);
    page.texts.push_back({fx, fy + edge + 4.5, 9,
                          "face " + face.name + "   id " + std::to_string(face.marker_id) +
                              "   top edge towards " + axis_name(face.v_B)});
  }
  return pages;
}

// ---- PDF ----

double pt(double mm) {
  return mm * 72.0 / kMmPerInch;
}

std::string pdf_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '(' || c == ')' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

std::string pdf_content(const Page& page) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  const double H = pt(kPageHeightMm);
  // A rectangle in PDF user space (origin bottom-left, y up).
  const auto re = [&](const Rect& r) {
    s << pt(r.x) << ' ' << H - pt(r.y + r.h) << ' ' << pt(r.w) << ' ' << pt(r.h) << " re\n";
  };
  s << "0 g\n";
  for (const Rect& r : page.black) re(r);
  if (!page.black.empty()) s << "f\n";
  for (const auto& band : page.bands) {
    re(band[0]);
    re(band[1]);
    s << "f*\n";  // even-odd: the outer square minus the inner one
  }
  // Circles as four cubic Beziers (control distance 0.5523 r).
  constexpr double kKappa = 0.5522847498;
  for (const Page::Disc& d : page.discs) {
    const double cx = pt(d.cx), cy = H - pt(d.cy), r = pt(d.r), k = kKappa * r;
    s << cx + r << ' ' << cy << " m\n";
    s << cx + r << ' ' << cy + k << ' ' << cx + k << ' ' << cy + r << ' ' << cx << ' ' << cy + r
      << " c\n";
    s << cx - k << ' ' << cy + r << ' ' << cx - r << ' ' << cy + k << ' ' << cx - r << ' ' << cy
      << " c\n";
    s << cx - r << ' ' << cy - k << ' ' << cx - k << ' ' << cy - r << ' ' << cx << ' ' << cy - r
      << " c\n";
    s << cx + k << ' ' << cy - r << ' ' << cx + r << ' ' << cy - k << ' ' << cx + r << ' ' << cy
      << " c\n";
    s << "f\n";
  }
  s << "0.4 G 0.3 w [3 2] 0 d\n";
  for (const Rect& r : page.cut_lines) re(r);
  if (!page.cut_lines.empty()) s << "S\n";
  s << "[] 0 d 0 G 0.3 w\n";
  for (const auto& l : page.lines) {
    s << pt(l[0]) << ' ' << H - pt(l[1]) << " m " << pt(l[2]) << ' ' << H - pt(l[3]) << " l\n";
  }
  if (!page.lines.empty()) s << "S\n";
  for (const Text& t : page.texts) {
    s << "BT /F1 " << t.size_pt << " Tf " << pt(t.x) << ' ' << H - pt(t.y) << " Td ("
      << pdf_escape(t.text) << ") Tj ET\n";
  }
  return s.str();
}

std::string pdf_document(const std::vector<Page>& pages) {
  // Objects: 1 catalog, 2 page tree, 3 font, then per page its page object and content stream.
  std::vector<std::string> objects;
  std::string kids;
  for (size_t i = 0; i < pages.size(); ++i) kids += std::to_string(4 + 2 * i) + " 0 R ";
  objects.push_back("<< /Type /Catalog /Pages 2 0 R >>");
  objects.push_back("<< /Type /Pages /Kids [ " + kids + "] /Count " + std::to_string(pages.size()) +
                    " >>");
  objects.push_back(
      "<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>");
  char media[64];
  std::snprintf(media, sizeof media, "[0 0 %.3f %.3f]", pt(kPageWidthMm), pt(kPageHeightMm));
  for (size_t i = 0; i < pages.size(); ++i) {
    const std::string content = pdf_content(pages[i]);
    objects.push_back("<< /Type /Page /Parent 2 0 R /MediaBox " + std::string(media) +
                      " /Resources << /Font << /F1 3 0 R >> >> /Contents " +
                      std::to_string(5 + 2 * i) + " 0 R >>");
    objects.push_back("<< /Length " + std::to_string(content.size()) + " >>\nstream\n" + content +
                      "endstream");
  }
  std::string pdf = "%PDF-1.4\n%\xE2\xE3\xCF\xD3\n";
  std::vector<size_t> offsets;
  for (size_t i = 0; i < objects.size(); ++i) {
    offsets.push_back(pdf.size());
    pdf += std::to_string(i + 1) + " 0 obj\n" + objects[i] + "\nendobj\n";
  }
  const size_t xref = pdf.size();
  pdf += "xref\n0 " + std::to_string(objects.size() + 1) + "\n0000000000 65535 f \n";
  for (size_t offset : offsets) {
    char entry[32];
    std::snprintf(entry, sizeof entry, "%010zu 00000 n \n", offset);  // 20 bytes each
    pdf += entry;
  }
  pdf += "trailer\n<< /Size " + std::to_string(objects.size() + 1) +
         " /Root 1 0 R >>\nstartxref\n" + std::to_string(xref) + "\n%%EOF\n";
  return pdf;
}

// ---- PNG ----

cv::Mat rasterise(const vision::CubeModel& model, const Page& page, int dpi) {
  const double k = dpi / kMmPerInch;  // pixels per mm
  const auto px = [&](double mm) { return static_cast<int>(std::lround(mm * k)); };
  cv::Mat sheet(px(kPageHeightMm), px(kPageWidthMm), CV_8UC1, cv::Scalar(255));
  // A region [a, b) mm covers pixels px(a) .. px(b) - 1: edges land on the nearest pixel.
  // Each marker resampled into its pixel box: nearest for the square cells (crisp edges on the
  // nearest pixel), area for the seed marker's disc.
  const bool seed = model.family.kind == vision::MarkerKind::kSeed;
  for (const Page::MarkerBox& m : page.markers) {
    const Rect& r = m.box;
    const cv::Rect box(px(r.x), px(r.y), px(r.x + r.w) - px(r.x), px(r.y + r.h) - px(r.y));
    cv::Mat marker;
    cv::resize(vision::marker_image(model.family, m.id, seed ? 40 : 1), marker, box.size(), 0, 0,
               seed ? cv::INTER_AREA : cv::INTER_NEAREST);
    marker.copyTo(sheet(box));
  }
  const int thin = std::max(1, px(0.15));
  const double dash = 3.0 * kMmPerInch / 72.0, gap = 2.0 * kMmPerInch / 72.0;  // as in the PDF
  for (const Rect& r : page.cut_lines) {
    const cv::Point2d corners[4] = {
        {r.x, r.y}, {r.x + r.w, r.y}, {r.x + r.w, r.y + r.h}, {r.x, r.y + r.h}};
    for (int s = 0; s < 4; ++s) {
      const cv::Point2d a = corners[s], b = corners[(s + 1) % 4];
      const double length = cv::norm(b - a);
      for (double t = 0; t < length; t += dash + gap) {
        const cv::Point2d p0 = a + (b - a) * (t / length);
        const cv::Point2d p1 = a + (b - a) * (std::min(t + dash, length) / length);
        cv::line(sheet, cv::Point(px(p0.x), px(p0.y)), cv::Point(px(p1.x), px(p1.y)),
                 cv::Scalar(100), thin);
      }
    }
  }
  for (const auto& l : page.lines) {
    cv::line(sheet, cv::Point(px(l[0]), px(l[1])), cv::Point(px(l[2]), px(l[3])), cv::Scalar(0),
             thin);
  }
  for (const Text& t : page.texts) {
    // Hershey simplex at scale 1 has a cap height of about 22 px; sized to the point size.
    const double cap_px = 0.7 * t.size_pt * kMmPerInch / 72.0 * k;
    cv::putText(sheet, t.text, cv::Point(px(t.x), px(t.y)), cv::FONT_HERSHEY_SIMPLEX, cap_px / 22.0,
                cv::Scalar(0), std::max(1, static_cast<int>(std::lround(cap_px / 10))),
                cv::LINE_AA);
  }
  return sheet;
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void run_markers(const MarkersOptions& o) {
  const std::string ext = lower_extension(o.out_path);
  if (ext != ".pdf" && ext != ".png") {
    fail("--out " + o.out_path + ": unknown extension '" + ext + "': expected .pdf or .png");
  }
  vision::CubeModel model;
  try {
    model = vision::load_cube_model(o.cube_path);
  } catch (const std::exception& e) {
    fail(std::string("--cube: ") + e.what());
  }
  const std::vector<Page> pages = layout(model);
  if (ext == ".pdf") {
    std::ofstream out(o.out_path, std::ios::binary);
    const std::string pdf = pdf_document(pages);
    out.write(pdf.data(), static_cast<std::streamsize>(pdf.size()));
    if (!out) fail("cannot write " + o.out_path);
    std::cout << "wrote " << o.out_path << " (" << pages.size() << " A4 page"
              << (pages.size() > 1 ? "s" : "") << ")\n";
    return;
  }
  // PNG: one file per page; more than one page gets -1, -2, ... before the extension.
  for (size_t i = 0; i < pages.size(); ++i) {
    std::filesystem::path path = o.out_path;
    if (pages.size() > 1) {
      path.replace_filename(path.stem().string() + "-" + std::to_string(i + 1) +
                            path.extension().string());
    }
    bool ok = false;
    try {
      ok = cv::imwrite(path.string(), rasterise(model, pages[i], o.dpi));
    } catch (const cv::Exception& e) {
      fail("cannot write " + path.string() + ": " + e.msg);
    }
    if (!ok) fail("cannot write " + path.string());
    std::cout << "wrote " << path.string() << " (A4 at " << o.dpi << " dpi)\n";
  }
}

}  // namespace

void register_markers(CLI::App& app) {
  auto options = std::make_shared<MarkersOptions>();
  CLI::App* cmd = app.add_subcommand(
      "markers", "Print the cube's six markers at exact scale with cut lines and face labels");
  cmd->add_option("--cube", options->cube_path, "Cube model (JSON)")->required();
  cmd->add_option("--out", options->out_path, "Output: FILE.pdf (vector) or FILE.png (--dpi)")
      ->required();
  cmd->add_option("--dpi", options->dpi, "PNG resolution, dots per inch")
      ->check(CLI::Range(50, 2400))
      ->capture_default_str();
  cmd->callback(command_callback("markers", [options] { run_markers(*options); }));
}

}  // namespace cubexr::tools
