# Sourced by the checks that run Python clients (tools/check-recordings, tools/cluster):
#   make_venv VENV REQUIREMENTS.txt
# makes a virtual environment at VENV with the pinned REQUIREMENTS, again only when they change.
make_venv() {
    local venv=$1 requirements=$2
    if ! cmp -s "$requirements" "$venv/.requirements" 2>/dev/null; then
        python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$requirements"
        cp "$requirements" "$venv/.requirements"
    fi
}
