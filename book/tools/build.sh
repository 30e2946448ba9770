#!/usr/bin/env bash
# Build the Jupyter Book (HTML) into book/_build/html.
#
#   bash book/tools/build.sh            # incremental build (changed pages; every page if the package changed)
#   bash book/tools/build.sh --clean    # remove book/_build first
#
# - Every notebook is executed (execute_notebooks: force); a cell that raises
#   aborts the build with a non-zero exit (raise_on_error: true). The log, with
#   the traceback, is kept in book/_build/build.log and, on failure, copied to
#   book/_build/html/reports/build.log (myst-nb's own reports/<page>.err.log is
#   only written when raise_on_error is false).
# - Sphinx warnings fail the build (-W) and nitpicky mode is on (-n).
# - MathJax is fetched once from the npm registry (book/tools/fetch_mathjax.sh).
# - Afterwards book/tools/check_offline.py fails the build if any built page or
#   stylesheet loads anything from another host.
#
# PYTHON selects the interpreter (default: .venv/bin/python at the repo root).
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "${REPO_ROOT}"

PYTHON="${PYTHON:-.venv/bin/python}"
if ! "${PYTHON}" -c "import jupyter_book" >/dev/null 2>&1; then
    echo "build.sh: ${PYTHON} cannot import jupyter_book (set PYTHON=... or create .venv)" >&2
    exit 1
fi

if [[ "${1:-}" == "--clean" ]]; then
    rm -rf book/_build
fi

if [[ -e book/_static ]]; then
    echo "build.sh: book/_static/ exists. Jupyter Book 1 would then add every .js/.css" >&2
    echo "  file under every html_static_path folder (including all of MathJax) to" >&2
    echo "  every page. Put custom assets in another folder; see book/_config.yml." >&2
    exit 1
fi

START=$(date +%s)

bash book/tools/fetch_mathjax.sh

# Silence debugpy's "frozen modules" notice on the kernels' stderr.
export PYDEVD_DISABLE_FILE_VALIDATION=1

# jupyter_book has no __main__; call its click entry point with the venv's python
# so the kernel and the build use the same environment.
mkdir -p book/_build
# Sphinx re-reads (and myst-nb re-executes) only the pages whose source changed. A page's output
# also depends on the package, so when the package's source digest (replication.artefacts) is not
# the one of the last successful build, every page is rebuilt (--all).
DIGEST_FILE=book/_build/.source_digest
DIGEST=$("${PYTHON}" -c 'from replication.artefacts import source_digest; print(source_digest())' 2>/dev/null || echo unknown)
ALL=()
if [[ "$(cat "${DIGEST_FILE}" 2>/dev/null)" != "${DIGEST}" ]]; then
    ALL=(--all)
    echo "build.sh: the package changed since the last build: every page is rebuilt"
fi
rm -f "${DIGEST_FILE}"
LOG=book/_build/build.log
if ! "${PYTHON}" -c 'from jupyter_book.cli.main import main; main()' \
        build book/ --builder html -W -n "${ALL[@]}" 2>&1 | tee "${LOG}"; then
    # With raise_on_error: true, myst-nb aborts before it writes
    # reports/<page>.err.log, so keep the whole log (it holds the traceback).
    mkdir -p book/_build/html/reports
    cp "${LOG}" book/_build/html/reports/build.log
    echo "build.sh: BUILD FAILED; full log with traceback: book/_build/html/reports/build.log" >&2
    exit 1
fi

"${PYTHON}" book/tools/check_offline.py book/_build/html
echo "${DIGEST}" > "${DIGEST_FILE}"

# index.html is a redirect to intro.html that sphinx-external-toc writes only
# when it is missing; touch it so its mtime marks the last successful build
# (tests/test_book_browser.py rebuilds when sources are newer than it).
touch book/_build/html/index.html

END=$(date +%s)
echo "build.sh: book built in $((END - START)) s -> book/_build/html/index.html"
