#!/usr/bin/env bash
# Make MathJax 3 available to the book offline.
#
# Downloads the pinned `mathjax` tarball from the npm registry with `npm pack`
# (no node_modules tree needed), checks it against the pinned sha512, and
# copies the parts that `tex-chtml.js` loads at run time into
#
#     book/_mathjax/mathjax/
#
# `book/_config.yml` lists `_mathjax` in `html_static_path`, so Sphinx copies it
# to `_build/html/_static/mathjax/` and `mathjax_path: mathjax/tex-chtml.js`
# points there. MathJax resolves fonts and TeX extensions relative to its own
# URL (`[mathjax]/output/chtml/fonts/woff-v2`, `[mathjax]/input/tex/extensions`),
# so those folders are copied next to it.
#
# Why not `book/_static/mathjax/`: Jupyter Book 1 adds *every* .js/.css file in
# every html_static_path folder as a <script>/<link> on every page whenever
# `book/_static/` exists (jupyter_book/config.py, "Initialize static files").
# With MathJax there that would inject ~150 MathJax component scripts per page.
#
# Idempotent: does nothing when the pinned version is already in place.
# Usage (from anywhere): bash book/tools/fetch_mathjax.sh
set -euo pipefail

MATHJAX_VERSION="3.2.2"
MATHJAX_INTEGRITY="sha512-Bt+SSVU8eBG27zChVewOicYs7Xsdt40qm4+UpHyX7k0/O9NliPc+x77k1/FEsPsjKPZGJvtRZM1vO+geW0OhGw=="

BOOK_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DEST="${BOOK_DIR}/_mathjax/mathjax"
STAMP="${DEST}/.mathjax-version"

if [[ -f "${STAMP}" && "$(cat "${STAMP}")" == "${MATHJAX_VERSION}" \
      && -f "${DEST}/tex-chtml.js" \
      && -f "${DEST}/output/chtml/fonts/woff-v2/MathJax_Main-Regular.woff" ]]; then
    echo "fetch_mathjax: MathJax ${MATHJAX_VERSION} already present in ${DEST}"
    exit 0
fi

if ! command -v npm >/dev/null 2>&1; then
    echo "fetch_mathjax: npm not found; install Node.js/npm (Debian: apt-get install -y npm)" >&2
    exit 1
fi

TMP="$(mktemp -d)"
trap 'rm -rf "${TMP}"' EXIT

echo "fetch_mathjax: fetching mathjax@${MATHJAX_VERSION} from the npm registry"
TARBALL="$(cd "${TMP}" && npm pack --silent "mathjax@${MATHJAX_VERSION}" | tail -n 1)"
TARBALL="${TMP}/${TARBALL}"

GOT="sha512-$(openssl dgst -sha512 -binary "${TARBALL}" | base64 | tr -d '\n')"
if [[ "${GOT}" != "${MATHJAX_INTEGRITY}" ]]; then
    echo "fetch_mathjax: integrity mismatch for ${TARBALL}" >&2
    echo "  expected ${MATHJAX_INTEGRITY}" >&2
    echo "  got      ${GOT}" >&2
    exit 1
fi

tar -xzf "${TARBALL}" -C "${TMP}"
SRC="${TMP}/package/es5"

STAGE="${TMP}/stage"
mkdir -p "${STAGE}/output/chtml/fonts" "${STAGE}/input/tex"
cp    "${SRC}/tex-chtml.js"                     "${STAGE}/"
cp -r "${SRC}/output/chtml/fonts/woff-v2"       "${STAGE}/output/chtml/fonts/"
# TeX packages that tex-chtml.js autoloads on demand (\require, \color, \cancel, ...)
cp -r "${SRC}/input/tex/extensions"             "${STAGE}/input/tex/"
# Components the right-click menu loads on demand (accessibility, speech)
cp -r "${SRC}/a11y" "${SRC}/ui" "${SRC}/sre"    "${STAGE}/"
cp    "${TMP}/package/LICENSE"                  "${STAGE}/LICENSE"
echo "${MATHJAX_VERSION}" > "${STAGE}/.mathjax-version"

rm -rf "${DEST}"
mkdir -p "$(dirname "${DEST}")"
mv "${STAGE}" "${DEST}"
echo "fetch_mathjax: installed MathJax ${MATHJAX_VERSION} into ${DEST} ($(du -sh "${DEST}" | cut -f1))"
