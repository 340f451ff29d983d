# Sourced by the script tests: the real Colin27 head (Debian's mricron-data, installed by
# deploy/setup.sh) compressed into a .zcv.
#   compress_head BUILD OUT.zcv [TARGET]      (TARGET: 7% unless given)
compress_head() {
  "$1/client/zerocast" compress /usr/share/mricron/templates/ch2.nii.gz -o "$2" \
    --target "${3:-7%}" > /dev/null 2>&1
}

# scratch_head BUILD [TARGET]: sets $work, a scratch directory removed on exit, holding the
# compressed head as $work/head.zcv.
scratch_head() {
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  compress_head "$1" "$work/head.zcv" "${2:-7%}"
}
