#!/usr/bin/env bash
# Opens the report page in headless Debian Chromium and fails if any image
# (every <img>, and every SVG the page links) is missing, did not load, or
# is blank (a single colour), or if any link or image source leaves the
# report's folder (a scheme such as javascript:, another origin, ../);
# saves a screenshot of the page.
#
#   tests/browser/check-report.sh [PAGE] [SCREENSHOT]
#
# PAGE defaults to out/report/index.html, SCREENSHOT to
# PAGE's folder/screenshot.png. Installs Debian's chromium package when
# /usr/bin/chromium is missing (needs root, as on CI). The page is served
# from a copy of its folder on 127.0.0.1 (python3 -m http.server), so the
# check reads pixels like any browser would, without file:// restrictions.
set -euo pipefail

PAGE=${1:-out/report/index.html}
fail() { echo "check-report: FAIL: $*" >&2; exit 1; }

[ -f "$PAGE" ] || fail "$PAGE does not exist (run the report first)"
REPORT_DIR=$(cd "$(dirname "$PAGE")" && pwd)
PAGE_NAME=$(basename "$PAGE")
SHOT=${2:-$REPORT_DIR/screenshot.png}

CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$CHROMIUM" ]; then
    echo "check-report: installing Debian's chromium" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq chromium >/dev/null
fi
[ -x "$CHROMIUM" ] || fail "no $CHROMIUM"
command -v python3 >/dev/null || fail "python3 is needed to serve the page"

WORK=$(mktemp -d)
SERVER_PID=
cleanup() {
    if [ -n "$SERVER_PID" ]; then kill "$SERVER_PID" 2>/dev/null || true; fi
    rm -rf "$WORK"
}
trap cleanup EXIT

# A copy of the report with the checker page beside it (same origin).
mkdir -p "$WORK/site"
cp -R "$REPORT_DIR"/. "$WORK/site/"
rm -f "$WORK/site/$(basename "$SHOT")"
cat > "$WORK/site/__check.html" <<HTML
<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>check</title></head>
<body>
<pre id="result">PENDING</pre>
<iframe id="page" src="$PAGE_NAME" style="width:1400px;height:800px"></iframe>
<script>
function verdict(img) {
  var r = {src: img.getAttribute('src'), w: img.naturalWidth, h: img.naturalHeight, ok: false, why: ''};
  if (!img.complete || img.naturalWidth === 0) { r.why = 'did not load'; return r; }
  try {
    var c = document.createElement('canvas');
    var w = Math.min(img.naturalWidth, 400), h = Math.min(img.naturalHeight, 400);
    c.width = w; c.height = h;
    var ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0, w, h);
    var d = ctx.getImageData(0, 0, w, h).data;
    var first = [d[0], d[1], d[2]], differ = 0;
    for (var i = 0; i < d.length; i += 4) {
      if (d[i] !== first[0] || d[i + 1] !== first[1] || d[i + 2] !== first[2]) differ++;
    }
    var frac = differ / (w * h);
    if (frac < 0.005) { r.why = 'blank (' + (100 * frac).toFixed(3) + '% of pixels differ from the first)'; return r; }
    r.ok = true; r.why = (100 * frac).toFixed(1) + '% non-background';
  } catch (e) { r.why = 'pixels unreadable: ' + e; }
  return r;
}
// Links and image sources: same origin, plain http, inside the report's
// folder (fragments excepted).
function strayLinks(doc) {
  var folder = new URL('.', doc.baseURI).href;
  var out = [];
  Array.prototype.forEach.call(doc.querySelectorAll('a[href], img[src]'), function (el) {
    var raw = el.getAttribute(el.tagName === 'A' ? 'href' : 'src');
    if (raw.charAt(0) === '#') return;
    var u = new URL(raw, doc.baseURI);
    if (u.protocol !== 'http:' || u.origin !== location.origin || u.href.indexOf(folder) !== 0) {
      out.push({src: raw, w: 0, h: 0, ok: false, why: 'leaves the report folder (' + u.protocol + ')'});
    }
  });
  return out;
}
// The SVGs the page links, loaded as images.
function linkedSvgs(doc) {
  return Array.prototype.filter.call(doc.querySelectorAll('a[href]'), function (a) {
    return /\.svg$/.test(a.getAttribute('href'));
  }).map(function (a) {
    var img = new Image();
    img.src = new URL(a.getAttribute('href'), doc.baseURI).pathname.split('/').pop();
    return img;
  });
}
function loaded(img) {
  return img.complete ? Promise.resolve() : new Promise(function (ok) { img.onload = ok; img.onerror = ok; });
}
function check(imgs) {
  var doc = document.getElementById('page').contentDocument;
  var out = imgs.map(verdict).concat(strayLinks(doc));
  var bad = out.filter(function (r) { return !r.ok; });
  document.getElementById('result').textContent =
    (imgs.length === 0 ? 'FAIL no images on the page' : bad.length ? 'FAIL' : 'OK') + '\n' + JSON.stringify(out);
}
document.getElementById('page').addEventListener('load', function () {
  var doc = document.getElementById('page').contentDocument;
  // The checker sits beside the page: a linked SVG's file name loads here.
  var all = Array.prototype.slice.call(doc.images).concat(linkedSvgs(doc));
  Promise.all(all.map(loaded)).then(function () { check(all); });
});
</script>
</body></html>
HTML

# Serve it on a free port.
PORT=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
python3 -m http.server "$PORT" --bind 127.0.0.1 --directory "$WORK/site" >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
for _ in $(seq 1 50); do
    python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$PORT/$PAGE_NAME')" 2>/dev/null && break
    sleep 0.2
done

FLAGS=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run
       --disable-background-networking --disable-component-update --disable-sync
       --disable-dev-shm-usage)

DOM=$(timeout 120 "$CHROMIUM" "${FLAGS[@]}" --user-data-dir="$(mktemp -d -p "$WORK")" \
      --virtual-time-budget=30000 --dump-dom "http://127.0.0.1:$PORT/__check.html" 2>"$WORK/chromium.log") \
    || { tail -5 "$WORK/chromium.log" >&2; fail "chromium did not render the page"; }
RESULT=$(printf '%s' "$DOM" | python3 -c '
import html, re, sys
m = re.search(r"<pre id=\"result\">(.*?)</pre>", sys.stdin.read(), re.S)
print(html.unescape(m.group(1)) if m else "FAIL no result from the checker page")
')
STATUS=${RESULT%%$'\n'*}
DETAIL=$(printf '%s\n' "$RESULT" | sed -n '2,$p')
printf '%s' "$DETAIL" | python3 -c '
import json, sys
text = sys.stdin.read().strip()
for r in (json.loads(text) if text else []):
    print("  %-4s %-28s %5dx%-5d %s" % ("ok" if r["ok"] else "BAD", r["src"], r["w"], r["h"], r["why"]))
' || true
[ "$STATUS" = "OK" ] || fail "images missing or blank on $PAGE: $STATUS"

# The screenshot, for people and CI artefacts.
timeout 120 "$CHROMIUM" "${FLAGS[@]}" --user-data-dir="$(mktemp -d -p "$WORK")" \
    --hide-scrollbars --window-size=1400,3000 --virtual-time-budget=30000 \
    --screenshot="$WORK/shot.png" "http://127.0.0.1:$PORT/$PAGE_NAME" 2>>"$WORK/chromium.log" \
    || { tail -5 "$WORK/chromium.log" >&2; fail "chromium could not take a screenshot"; }
[ -s "$WORK/shot.png" ] || fail "empty screenshot"
SIZE=$(wc -c <"$WORK/shot.png")
[ "$SIZE" -gt 20000 ] || fail "screenshot of $SIZE bytes: the page looks blank"
cp "$WORK/shot.png" "$SHOT.tmp-$$" && mv "$SHOT.tmp-$$" "$SHOT"

N=$(printf '%s' "$DETAIL" | python3 -c 'import json,sys; print(len(json.load(sys.stdin)))')
echo "check-report: OK: $N images (PNGs shown, SVGs linked) loaded and non-blank, every link inside the report on $PAGE; screenshot $SHOT"
