#!/usr/bin/env bash
# rename_internal.sh: gives everything that is not public the internal prefix, as nng keeps
# nni_ beside nng_: lugre_X -> lugri_X and LUGRE_X -> LUGRI_X for every function, variable,
# type, enumerator and macro the sources define that include/lugre/*.h does not declare, and
# the request handlers h_X -> lugri_h_X. "i" for internal; the same length as "lugre", so no
# column or line length moves.
#
# The lists are found at run time, never frozen, so that the script can be run again after
# other branches are merged:
#   - nm of every object file of the default build (functions and variables, static ones too
#     when the compiler kept them), the protoc-c objects left out;
#   - scans of the C files, comments and strings blanked: #define, typedef, struct/union/enum
#     tags, enumerators, functions and file-scope variables declared at column 0;
#   - public: every lugre_/LUGRE_ word in the code (not the comments) of include/lugre/*.h;
#     generated: lugre__v1__*, Lugre__V1__*, LUGRE__V1__* (never matched: lugre_ + a letter).
# A name is left alone when it is also bound outside C: it occurs in a file this script does
# not rewrite (CMake, shell, Python, proto, CI, docker, deploy: a compile definition, a target,
# an option) or as a whole string or $NAME in one it does (an environment variable).
# Globs in prose (h_<request>, lugre_registry_*) follow when every name they cover is renamed.
# Stale references are fixed too: a lugre_X (or h_X) still written somewhere while lugri_X is
# what the tree defines (code merged after an earlier run). It stops, changing nothing, when
# two old names would become one new name (then add an override below).
#
# Rewritten, with word boundaries (sed \< \>): *.c, *.h and *.md under common/ server/ sim/ cert/
# client/ tests/ fuzz/ bench/ examples/ docs/, and every README*.md. Never touched:
# include/lugre/, file names, CMake files, scripts, Python, the proto.
#
# Idempotent: a second run finds nothing to rename and writes no file.
#
# usage: tests/tools/rename_internal.sh [--no-build] [--build-dir DIR] [--dry-run | --check]
#   --no-build   use the object files already in DIR (default build/default) as they are
#   --dry-run    print the map (old new kind) and what is left alone; change nothing
#   --check      change nothing; exit 1 when something would be renamed (for CI)
# Without --no-build it first runs `cmake --preset default` and builds (CMAKE_C_COMPILER_LAUNCHER
# from the environment is honoured by CMake, e.g. ccache).
set -euo pipefail

die() { echo "rename_internal: $*" >&2; exit 2; }
usage() { sed -n '/^# usage:/,/^set -e/p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; }

build_dir=build/default do_build=1 mode=apply
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) do_build=0 ;;
    --build-dir) [ $# -ge 2 ] || die "--build-dir needs a directory"; build_dir=$2; shift ;;
    --dry-run) mode=dry ;;
    --check) mode=check ;;
    -h|--help) usage; exit 0 ;;
    *) usage >&2; exit 2 ;;
  esac
  shift
done

root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel) || die "not in a git checkout"
cd "$root"
self=tests/tools/rename_internal.sh

# Where two old names would meet in one new name, the one named here takes another. The
# handler h_step is lugri_h_step; the shared step path lugre_h_step (Step and every BatchStep
# item) becomes lugri_h_step_apply. An override applies only where its old name is found.
overrides="lugre_h_step=lugri_h_step_apply"

if [ "$do_build" = 1 ]; then
  if [ "$build_dir" = build/default ]; then
    cmake --preset default >/dev/null
  fi
  # A merge that mixes old and new names does not build until this script has run: go on
  # with the objects there are (the scans alone find every name; nm only confirms them).
  cmake --build "$build_dir" -j"${JOBS:-2}" >"$build_dir/rename_internal.build.log" 2>&1 ||
    echo "rename_internal: note: the build failed (see $build_dir/rename_internal.build.log);" \
         "going on with the scans and the objects there are" >&2
fi
[ -d "$build_dir" ] || die "no build directory $build_dir (run without --no-build)"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The files: rewritten (C and Markdown in the listed folders, READMEs) and bound (the rest
# of the checkout's text files, where a name is not a C identifier only).
git ls-files -co --exclude-standard >"$tmp/all"
grep -E '^(common|server|sim|cert|client|tests|fuzz|bench|examples|docs)/.*\.(c|h|md)$|(^|/)README[^/]*\.md$' \
  "$tmp/all" | grep -v '^include/' >"$tmp/rewrite" || true
grep -E '\.(c|h)$' "$tmp/rewrite" >"$tmp/cfiles" || true
grep -vxF -f "$tmp/rewrite" "$tmp/all" | grep -v '^include/lugre/' | grep -vxF "$self" |
  while IFS= read -r f; do [ -f "$f" ] && printf '%s\0' "$f"; done |
  xargs -0 -r grep -Il . >"$tmp/bound" || true
ls include/lugre/*.h >"$tmp/public"

# nm: "kind name" for the objects of the build, generated protobuf code aside.
find "$build_dir" -name '*.o' ! -name '*.pb-c.c.o' -print0 |
  xargs -0 -r nm --defined-only -A 2>/dev/null |
  awk '{ f = $1; sub(/:.*/, "", f); t = $(NF-1); n = $NF; sub(/\..*/, "", n)
         if (n !~ /^(lugre|lugri)_[a-z0-9]|^(lugri_)?h_[a-z0-9_]+$/) next
         if (n ~ /^(lugri_)?h_/) { if (t == "T" && f ~ /\/server\//) print "handler", n; next }
         if (t ~ /[TtWw]/) print "function", n; else if (t ~ /[DdBbRrCG]/) print "variable", n }' |
  sort -u >"$tmp/nm"

perl - "$tmp" "$overrides" "$mode" <<'PERL'
use strict; use warnings;
my ($tmp, $overrides, $mode) = @ARGV;
sub lines { open my $h, '<', $_[0] or die "$_[0]: $!"; my @l = <$h>; chomp @l; @l }
sub slurp { open my $h, '<', $_[0] or die "$_[0]: $!"; local $/; my $t = <$h>; $t // '' }
# Comments, strings and character constants replaced by spaces (newlines kept).
sub code_only {
    my $t = shift;
    $t =~ s{/\*.*?\*/|//[^\n]*|"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*'}
           { (my $m = $&) =~ s/[^\n]/ /g; $m }gse;
    $t;
}
my $ID = qr/(?:lugre|lugri|LUGRE|LUGRI)_[A-Za-z0-9]\w*/;   # never lugre__v1__
my (%kind, %tokens, %public);
my %rank = (handler => 0, function => 1, variable => 2, type => 3, enumerator => 4,
            guard => 5, macro => 6);
sub def { my ($k, $n) = @_; $kind{$n} = $k if !exists $kind{$n} || $rank{$k} < $rank{$kind{$n}} }

for my $f (lines("$tmp/public")) {
    my $c = code_only(slurp($f));
    $public{$1} = 1 while $c =~ /\b($ID)\b/g;
}
my %in_public_comment;
for my $f (lines("$tmp/public")) {
    my $t = slurp($f);
    while ($t =~ /\b($ID)\b/g) { $in_public_comment{$1} = $f unless $public{$1} }
}
my (%envlike, %text_tokens);
for my $f (lines("$tmp/rewrite")) {
    my $t = slurp($f);
    $text_tokens{$1} = 1 while $t =~ /\b((?:$ID)|(?:lugri_)?h_[a-z0-9_]+)\b/g;
    $envlike{$1} = $f while $t =~ /(?:"|\$\{?)($ID)(?:"|=|\})/g;
}
for my $f (lines("$tmp/cfiles")) {
    my $t = slurp($f);
    my $c = code_only($t);
    $tokens{$1} = 1 while $c =~ /\b($ID|(?:lugri_)?h_[a-z0-9_]+)\b/g;
    while ($c =~ /^[ \t]*#[ \t]*define[ \t]+($ID)/mg) {
        my $n = $1;
        def($n =~ /_H$/ && $c =~ /#[ \t]*ifndef[ \t]+\Q$n\E\b/ ? 'guard' : 'macro', $n);
    }
    def('type', $1) while $c =~ /\b(?:struct|union|enum)\s+($ID)/g;
    # typedef ... NAME; and typedef R (*NAME)(...); braces balanced
    while ($c =~ /\btypedef\b/g) {
        my ($p, $depth, $s) = (pos($c), 0, '');
        while ($p < length $c) {
            my $ch = substr($c, $p++, 1);
            $depth++ if $ch eq '{';
            $depth-- if $ch eq '}';
            last if $ch eq ';' && $depth == 0;
            $s .= $ch if $depth == 0;
        }
        if ($s =~ /\(\s*\*\s*($ID)\s*\)/) { def('type', $1) }
        elsif ($s =~ /($ID)\s*(?:\[[^\]]*\]\s*)*$/) { def('type', $1) }
    }
    while ($c =~ /\benum\b[^{;()]*\{([^}]*)\}/g) {
        for my $item (split /,/, $1) { def('enumerator', $1) if $item =~ /^\s*($ID)\b/ }
    }
    def('function', $1) while $c =~ /^(?![ \t#]|typedef\b)[^=;(\n]*?[ \t*]($ID)\s*\(/mg;
    def('variable', $1)
        while $c =~ /^(?![ \t#]|typedef\b|return\b)(?:[\w*]+[ \t*]+)+($ID)\s*(?:\[[^\]]*\]\s*)*[=;]/mg;
    if ($f =~ m{^server/}) {   # handlers: non-static functions h_X at column 0
        while ($c =~ /^(?![ \t#]|static\b|typedef\b)[^=;(\n]*?[ \t*]((?:lugri_)?h_[a-z0-9_]+)\s*\(/mg) {
            def('handler', $1);
        }
    }
}
for (lines("$tmp/nm")) { my ($k, $n) = split ' '; def($k, $n) if $tokens{$n} }

# Words of the files left as they are (bound outside C).
my %bound;
for my $f (lines("$tmp/bound")) {
    my $t = slurp($f);
    while ($t =~ /\b($ID|h_[a-z0-9_]+)\b/g) { $bound{$1} //= $f }
}

my %over = map { split /=/ } grep { length } split /[\s,]+/, $overrides;
sub target {
    my $o = shift;
    return $over{$o} if exists $over{$o};
    return "lugri_$o" if $o =~ /^h_/;
    my $n = $o;
    $n =~ s/^lugre_/lugri_/ or $n =~ s/^LUGRE_/LUGRI_/;
    $n;
}
my (%map, %why, @kept);
for my $n (sort keys %kind) {
    next unless $n =~ /^(?:lugre_|LUGRE_|h_)/;
    next if $kind{$n} eq 'handler' ? $n !~ /^h_/ : $n =~ /^h_/;
    if ($public{$n}) { next }
    if ($bound{$n}) { push @kept, "$n\tbound outside C ($bound{$n})"; next }
    if ($envlike{$n}) { push @kept, "$n\tan environment variable or string ($envlike{$n})"; next }
    $map{$n} = target($n); $why{$n} = $kind{$n};
}
# Stale references: the old name is written, the new one is what is defined.
for my $n (sort keys %text_tokens) {
    next if exists $map{$n} || $public{$n} || $bound{$n} || $envlike{$n};
    next unless $n =~ /^(?:lugre_|LUGRE_|h_)/;
    my $t = target($n);
    next unless exists $kind{$t} && ($n !~ /^h_/ || $kind{$t} eq 'handler');
    $map{$n} = $t; $why{$n} = 'stale';
}
# Globs in prose, h_<request>() or lugre_registry_*: renamed when every name they cover is.
my %globs;
for my $f (lines("$tmp/rewrite")) {
    my $t = slurp($f);
    $globs{$1} = 1 while $t =~ /(?<![\w])((?:lugre|LUGRE|h)_(?:\w*_)?)(?=[*<])/g;
}
for my $g (sort keys %globs) {
    my $t = target($g);
    my @old = grep { index($_, $g) == 0 } keys %kind;
    next if grep { !exists $map{$_} } @old;                         # some stay: it stays
    next if grep { index($_, $g) == 0 } keys %public;
    next unless @old || grep { index($_, $t) == 0 } keys %kind;    # covers a renamed name
    $map{$g} = $t; $why{$g} = 'glob';
}
my (%by_target, @clash, @both);
for my $o (sort keys %map) {
    my $t = $map{$o};
    next if $why{$o} eq 'glob';
    push @clash, "$o and $by_target{$t} would both become $t" if exists $by_target{$t};
    $by_target{$t} = $o;
    # After a merge both spellings of one name are defined (old in the merged lines): they
    # become one, as they should; two things that only shared a name would fail the build.
    push @both, $o if $why{$o} ne 'stale' && exists $kind{$t};
}
if (@both) {
    my @show = @both > 6 ? (@both[0 .. 5], '...') : @both;
    printf STDERR "rename_internal: note: %d names are defined under both prefixes (a merge); "
        . "the old spelling becomes the new: %s\n", scalar @both, join(' ', @show);
}
if (@clash) {
    print STDERR "rename_internal: two old names would become one (add an override):\n";
    print STDERR "  $_\n" for @clash;
    exit 3;
}
open my $m, '>', "$tmp/map" or die; print $m "$_ $map{$_} $why{$_}\n" for sort keys %map; close $m;
open my $k, '>', "$tmp/kept" or die; print $k "$_\n" for @kept;
for my $n (sort keys %in_public_comment) {
    print $k "$n\tnamed in a comment of $in_public_comment{$n} (include/ is not rewritten)\n"
        if $map{$n};
}
close $k;
PERL

n=$(wc -l <"$tmp/map")
summary() {
  echo "rename_internal: $n names to rename"
  [ "$n" -gt 0 ] && awk '{ c[$3]++ } END { for (k in c) printf "  %-10s %d\n", k, c[k] }' "$tmp/map" | sort
  if [ -s "$tmp/kept" ]; then
    echo "left alone:"
    sed 's/^/  /' "$tmp/kept"
  fi
  return 0
}

case "$mode" in
  dry) cat "$tmp/map"; summary; exit 0 ;;
  check) summary; [ "$n" -eq 0 ]; exit ;;
esac
summary
[ "$n" -gt 0 ] || exit 0

# One sed script, one pass per file, only over the files that hold an old name.
awk '$3 == "glob" { printf "s/\\<%s\\([*<]\\)/%s\\1/g\n", $1, $2; next }
     { printf "s/\\<%s\\>/%s/g\n", $1, $2 }' "$tmp/map" >"$tmp/sed"
awk '{ print $1 }' "$tmp/map" >"$tmp/old"
: >"$tmp/touched"
while IFS= read -r f; do
  if grep -qwF -f "$tmp/old" "$f"; then
    sed -i -f "$tmp/sed" "$f"
    echo "$f" >>"$tmp/touched"
  fi
done <"$tmp/rewrite"
echo "rewrote $(wc -l <"$tmp/touched") files"
