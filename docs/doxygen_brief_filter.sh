#!/bin/sh
# Doxygen's INPUT_FILTER (docs/Doxyfile.in): with JAVADOC_AUTOBRIEF a brief description ends
# at the first ". ", so "Eq. (eq-walters2)" would end it at "Eq.". In the /// comments this
# writes the abbreviations' dots as Doxygen's "dot, backslash, space" (a dot that ends no
# sentence); the headers themselves are left as they are.
exec sed -e '\#///#s/\(Eqs\{0,1\}\|Figs\{0,1\}\|e\.g\|i\.e\|cf\|vs\|approx\|resp\|Ref\|Sec\)\. /\1.\\ /g' "$1"
