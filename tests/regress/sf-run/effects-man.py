import sys
comps=[]
for line in sys.stdin:
    line=line.rstrip("\n")
    if not line.startswith("  "):
        head,purpose=line.split(": ",1); kind,name=head.split(" ",1)
        comps.append((kind,name,purpose,[]))
    else:
        comps[-1][3].append(line.strip().split("\t"))
titles={"scene":"GLOBAL KEYS","flow":"FLOWS","integrator":"INTEGRATORS","effect":"EFFECTS"}
sec=None
for kind,name,purpose,params in comps:
    if titles[kind]!=sec:
        sec=titles[kind]; print(".Sh "+sec)
    print(".Ss %s %s" % (kind,name))
    print(purpose.replace("\\","\\e")+".")
    if params:
        print(".Bl -tag -width Ds")
        for pname,ptype,pdef,punit,pdoc in params:
            print(".It Cm %s Ar %s" % (pname,ptype))
            print("%s (default %s, unit %s)." % (pdoc.replace("\\","\\e"), pdef, punit.strip("[]")))
        print(".El")
