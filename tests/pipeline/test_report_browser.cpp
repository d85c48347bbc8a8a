// The report opened in a real browser: Debian's chromium, headless, offline,
// from a file:// URL. A copy of the page with a small inline script records
// what the browser made of it (images decoded, plots laid out, resources
// fetched) into the DOM, which --dump-dom prints.
//
// Skipped, with a message, when chromium is not installed
// (scripts/install-deps.sh installs it for the tests).
#include <gtest/gtest.h>

#include <regex>

#include "gtbuild/pipeline/build.hpp"
#include "outputs_fixture.hpp"

namespace gtbuild {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

std::string find_chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (::access(p, X_OK) == 0) return p;
  return "";
}

/// stdout of a shell command.
std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ::pclose(p);
  return out;
}

constexpr const char* kCheckScript = R"(<script>
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img'), loaded = 0, gallery = 0;
  imgs.forEach(function (i) {
    if (i.complete && i.naturalWidth > 0) ++loaded;
    if (i.closest('.gallery')) ++gallery;
  });
  var svgs = document.querySelectorAll('svg.plot'), laid = 0, bars = 0;
  svgs.forEach(function (s) {
    var b = s.getBoundingClientRect();
    if (b.width > 50 && b.height > 50) ++laid;
    bars += s.querySelectorAll('rect').length;
  });
  var external = performance.getEntriesByType('resource').filter(function (e) {
    return e.name.indexOf('file:') !== 0;
  }).length;
  var d = document.createElement('div');
  d.id = 'browser-check';
  d.setAttribute('data-images', imgs.length);
  d.setAttribute('data-loaded', loaded);
  d.setAttribute('data-gallery', gallery);
  d.setAttribute('data-svg', svgs.length);
  d.setAttribute('data-svg-laid-out', laid);
  d.setAttribute('data-bars', bars);
  d.setAttribute('data-external', external);
  // The frame with this run's facts (readable here thanks to --allow-file-access-from-files).
  var run = null;
  try { run = document.getElementById('run').contentDocument; } catch (e) {}
  d.setAttribute('data-run-plots', run ? run.querySelectorAll('svg.plot').length : -1);
  d.setAttribute('data-run-facts', run && run.getElementById('run-facts') ? 'yes' : 'no');
  // The review queue: each entry's overlay decoded, the SVG of outlines laid exactly over it, every outline inside it.
  var entries = document.querySelectorAll('#review li.review-entry'), overlaid = 0, rects = 0, inside = 0;
  entries.forEach(function (li) {
    var a = li.querySelector('a.outlined');
    if (!a) return;
    var img = a.querySelector('img'), svg = a.querySelector('svg');
    var bi = img.getBoundingClientRect(), bs = svg.getBoundingClientRect();
    if (img.complete && img.naturalWidth > 0 && bi.width > 100 && Math.abs(bi.width - bs.width) < 1 &&
        Math.abs(bi.height - bs.height) < 1 && Math.abs(bi.left - bs.left) < 1 && Math.abs(bi.top - bs.top) < 1)
      ++overlaid;
    svg.querySelectorAll('rect').forEach(function (r) {
      var b = r.getBoundingClientRect();
      ++rects;
      if (b.width > 0 && b.height > 0 && b.left >= bs.left - 1 && b.right <= bs.right + 1 && b.top >= bs.top - 1 &&
          b.bottom <= bs.bottom + 1)
        ++inside;
    });
  });
  d.setAttribute('data-review', entries.length);
  d.setAttribute('data-review-overlaid', overlaid);
  d.setAttribute('data-review-rects', rects);
  d.setAttribute('data-review-rects-inside', inside);
  d.setAttribute('data-nav-first', document.querySelector('nav a').getAttribute('href'));
  d.setAttribute('data-frames', document.querySelector('[data-stat=frames]').textContent);
  d.setAttribute('data-objects', document.querySelector('[data-stat=objects_found]').textContent);
  d.setAttribute('data-failed', document.querySelector('[data-stat=sequences_failed]').textContent);
  document.body.appendChild(d);
});
</script>)";

std::string attribute(const std::string& dom, const std::string& name) {
  const std::regex re("id=\"browser-check\"[^>]*\\s" + name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(dom, m, re) ? m[1].str() : "<missing>";
}

TEST(ReportBrowser, HeadlessChromiumShowsStatisticsPlotsAndGallery) {
  const std::string chromium = find_chromium();
  if (chromium.empty())
    GTEST_SKIP() << "chromium is not installed: the report was NOT opened in a browser "
                    "(bash scripts/install-deps.sh installs it)";
  TempDir t;
  test::write_fixture_sequence(t / "data/lab/a");
  test::write_fixture_sequence(t / "data/lab/b b");
  test::write_fixture_sequence(t / "data/broken");
  // An object at the image border: a frame to check.
  {
    std::vector<DepthImage> f = test::fixture_frames();
    f.resize(2);
    f[1] = f[0];
    test::paint(f[1], 0, 30, 20, 50, 1.2f);
    test::write_sequence(t / "data/lab/edge", f);
  }
  test::write_depth(t / "data/broken/depth/0001.png", test::flat(test::kOutW, test::kOutH + 2, 1.5f));
  BuildOptions o;
  o.dataset = t / "data";
  o.out = t / "out";
  o.config.label.min_component_size = 50;
  o.progress = false;
  const BuildResult r = run_build(o);
  ASSERT_EQ(r.exit_code(), 1);

  // The page as written, plus the check script, beside it (same relative links).
  std::string page = test::slurp(t / "out/report/index.html");
  const std::size_t end = page.rfind("</body>");
  ASSERT_NE(end, std::string::npos);
  page.insert(end, kCheckScript);
  test::write_text(t / "out/report/check.html", page);

  fs::create_directories(t / "profile");
  const std::string cmd = "timeout 120 '" + chromium +
                          "' --headless --no-sandbox --disable-gpu --disable-dev-shm-usage "
                          "--disable-background-networking --disable-component-update --disable-sync "
                          "--no-first-run --no-default-browser-check --host-resolver-rules='MAP * ~NOTFOUND' "
                          "--allow-file-access-from-files "
                          "--user-data-dir='" +
                          (t / "profile").string() + "' --virtual-time-budget=5000 --dump-dom 'file://" +
                          (t / "out/report/check.html").string() + "' 2>/dev/null";
  const std::string dom = run(cmd);
  ASSERT_NE(dom.find("id=\"browser-check\""), std::string::npos) << "chromium printed no checked DOM:\n"
                                                                 << dom.substr(0, 2000);
  // 2 built sequences x 3 frames + 2: every gallery thumbnail decoded by the browser, and the review's overlay.
  EXPECT_EQ(attribute(dom, "data-gallery"), "8");
  EXPECT_EQ(attribute(dom, "data-images"), "9");
  EXPECT_EQ(attribute(dom, "data-loaded"), "9");
  // The review queue first in the navigation: the border frame, its outline over its overlay.
  EXPECT_EQ(attribute(dom, "data-nav-first"), "#review");
  EXPECT_EQ(attribute(dom, "data-review"), "1");
  EXPECT_EQ(attribute(dom, "data-review-overlaid"), "1");
  EXPECT_EQ(attribute(dom, "data-review-rects"), "1");
  EXPECT_EQ(attribute(dom, "data-review-rects-inside"), "1");
  // The five corpus plots, laid out with their bars; the time per stage in the run's frame.
  EXPECT_EQ(attribute(dom, "data-svg"), "5");
  EXPECT_EQ(attribute(dom, "data-svg-laid-out"), "5");
  EXPECT_GE(std::stoi(attribute(dom, "data-bars")), 2 + 5 + 3 * 2);
  EXPECT_EQ(attribute(dom, "data-run-plots"), "1");
  EXPECT_EQ(attribute(dom, "data-run-facts"), "yes");
  // The corpus numbers, and nothing fetched from outside file://.
  EXPECT_EQ(attribute(dom, "data-frames"), "8");
  EXPECT_EQ(attribute(dom, "data-objects"), "5 / 5");
  EXPECT_EQ(attribute(dom, "data-failed"), "1");
  EXPECT_EQ(attribute(dom, "data-external"), "0");
  // The failure's reason is on the page the browser rendered.
  const std::size_t failures = dom.find("id=\"failures\"");
  ASSERT_NE(failures, std::string::npos);
  EXPECT_NE(dom.find("differs from the depth", failures), std::string::npos) << dom.substr(failures, 500);
}

}  // namespace
}  // namespace gtbuild
