#!/usr/bin/env bash
# The paper is cited by its title, never by a path outside the repository: README.md, docs/ and
# the report `lugre paper` writes (client/cli/paper/paper_report.c).
# usage: tests/tools/check_paper_citation.sh SOURCE_DIR
set -u
src=${1:-.}
title='Modelling and Development of Control Algorithm of Endoscopy'
rc=0
for f in README.md docs/*.md client/cli/paper/paper_report.c; do
  if grep -n 'shared/seed\|\.\./shared' "$src/$f"; then
    echo "check_paper_citation: $f cites the paper by a path" >&2; rc=1
  fi
done
for f in README.md docs/paper-claims.md docs/model.md client/cli/paper/paper_report.c; do
  grep -q "$title" "$src/$f" || { echo "check_paper_citation: $f does not name the paper" >&2; rc=1; }
done
exit $rc
