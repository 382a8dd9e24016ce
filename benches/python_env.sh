# Sourced by the bench scripts: sets PYTHON to an interpreter with numpy, scipy and pyarrow
# (the caller's $PYTHON, else target/bench-venv, created on first use).
if [ -z "${PYTHON:-}" ]; then
    if [ ! -x target/bench-venv/bin/python ]; then
        python3 -m venv target/bench-venv
        target/bench-venv/bin/pip install --quiet --disable-pip-version-check numpy scipy pyarrow
    fi
    PYTHON=target/bench-venv/bin/python
fi
