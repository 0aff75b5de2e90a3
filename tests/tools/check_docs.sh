#!/usr/bin/env bash
# The man pages and bash completions the build generates from the option tables: every option
# a program's --help lists is in its man page, the pages render without warnings, the
# completions are valid bash and complete commands, options and choices, and
# `cmake --install --component doc` puts them where man(1) and bash-completion look.
# usage: tests/tools/check_docs.sh BUILD_DIR
set -u
build=$(cd "$1" && pwd)
doc=$build/doc bin=$build/bin
rc=0
fail() { echo "check_docs: $*" >&2; rc=1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

# every option of --help is documented in the page (roff: \fB\-\-name\fR)
documented() { # PAGE HELP-TEXT WHAT
  local page=$1 help=$2 what=$3 o names
  names=" $(sed -n 's/^\\fB\\-\\-\(\([^\\]\|\\-\)*\)\\fR.*/\1/p' "$page" | sed 's/\\-/-/g' | tr '\n' ' ') "
  for o in $(printf '%s\n' "$help" | sed -n 's/^  --\([a-z0-9-]*\).*/\1/p'); do
    [ "$o" = help ] && continue
    [[ "$names" == *" $o "* ]] || fail "$page lacks --$o ($what)"
  done
}
for p in lugre.1 lugre-dwell.1 lugre-position.1; do
  [ -s "$doc/man1/$p" ] || fail "no $doc/man1/$p"
done
[ -s "$doc/man8/lugred.8" ] || fail "no $doc/man8/lugred.8"
documented "$doc/man1/lugre.1" "$("$bin/lugre" --help)" "lugre --help"
for c in $("$bin/lugre" --help | sed -n '/^commands:/,/^$/p' | awk 'NR > 1 && NF { print $1 }'); do
  # groff writes a hyphen in a name as \- (sweep\-gather)
  grep -qF ".SS lugre ${c//-/\\-}" "$doc/man1/lugre.1" || fail "lugre.1 lacks the command $c"
  documented "$doc/man1/lugre.1" "$("$bin/lugre" "$c" --help)" "lugre $c --help"
done
for p in lugre-dwell lugre-position; do
  documented "$doc/man1/$p.1" "$("$bin/$p" --help)" "$p --help"
done
documented "$doc/man8/lugred.8" "$("$bin/lugred" --help)" "lugred --help"

# the pages render without warnings
if command -v groff >/dev/null; then
  for f in "$doc"/man1/*.1 "$doc"/man8/*.8; do
    w=$(groff -man -Tutf8 -ww "$f" 2>&1 >/dev/null)
    [ -z "$w" ] || fail "$f: groff warns: $w"
  done
fi

# the completions are bash, and complete
for f in "$doc"/completions/*; do
  bash -n "$f" || fail "$f is not valid bash"
done
complete_words() { # FILE FUNCTION WORDS...: what bash would offer for the last word
  local file=$1 fn=$2; shift 2
  bash -c 'source "$1"; fn=$2; shift 2; COMP_WORDS=("$@"); COMP_CWORD=$((${#COMP_WORDS[@]} - 1));
           COMPREPLY=(); $fn; echo "${COMPREPLY[*]}"' _ "$file" "$fn" "$@"
}
expect() { # WANT GOT WHAT
  [[ " $2 " == *" $1 "* ]] || fail "completion of '$3' offers '$2', not '$1'"
}
L=$doc/completions/lugre
expect simulate "$(complete_words "$L" _lugre lugre sim)" "lugre sim"
expect fork "$(complete_words "$L" _lugre lugre --server tcp://h:1 fo)" "lugre --server EP fo"
expect --until "$(complete_words "$L" _lugre lugre simulate --unt)" "lugre simulate --unt"
expect svg "$(complete_words "$L" _lugre lugre paper --format s)" "lugre paper --format s"
expect --server "$(complete_words "$L" _lugre lugre --ser)" "lugre --ser"
expect --stations "$(complete_words "$doc/completions/lugre-dwell" _lugre_dwell lugre-dwell --st)" \
  "lugre-dwell --st"
expect realtime "$(complete_words "$doc/completions/lugre-dwell" _lugre_dwell lugre-dwell --mode r)" \
  "lugre-dwell --mode r"
expect off "$(complete_words "$doc/completions/lugre-position" _lugre_position lugre-position --compensation o)" \
  "lugre-position --compensation o"
expect --state-dir "$(complete_words "$doc/completions/lugred" _lugred lugred --state)" "lugred --state"

# installed where man and bash-completion look
cmake --install "$build" --prefix "$tmp/p" --component doc >/dev/null || fail "cmake --install failed"
for f in share/man/man1/lugre.1 share/man/man1/lugre-dwell.1 share/man/man1/lugre-position.1 \
         share/man/man8/lugred.8 share/bash-completion/completions/lugre \
         share/bash-completion/completions/lugre-dwell \
         share/bash-completion/completions/lugre-position share/bash-completion/completions/lugred; do
  [ -s "$tmp/p/$f" ] || fail "cmake --install did not install $f"
done
[ $rc -eq 0 ] && echo "check_docs: man pages and completions agree with the option tables"
exit $rc
