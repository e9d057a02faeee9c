#!/usr/bin/env python3
"""Lists the functions of designer/ and runtime/ longer than 100 lines (from `fn` to its closing
brace, tests included), longest first: `scripts/long-functions.py` prints nothing when none is.
A rough brace count over the source text (strings and line comments skipped), not a parser."""
import re,sys,glob
out=[]
for f in glob.glob('designer/**/*.rs',recursive=True)+glob.glob('runtime/**/*.rs',recursive=True):
    lines=open(f).read().split('\n')
    i=0
    while i<len(lines):
        m=re.match(r'\s*(pub(\([^)]*\))?\s+)?(async\s+)?fn\s+(\w+)',lines[i])
        if m:
            depth=0;started=False;j=i
            while j<len(lines):
                l=re.sub(r'"(\\.|[^"\\])*"','""',lines[j])
                l=re.sub(r"'(\\.|[^'\\])'","''",l)
                l=l.split('//')[0]
                for ch in l:
                    if ch=='{':depth+=1;started=True
                    elif ch=='}':depth-=1
                if started and depth<=0: break
                if not started and l.rstrip().endswith(';'): break
                j+=1
            n=j-i+1
            if n>100: out.append((n,f,i+1,m.group(4)))
        i+=1
for o in sorted(out,reverse=True): print(*o)
