import sys,collections,re,subprocess
asmf, dataf = sys.argv[1], sys.argv[2]
c=collections.Counter()
out=subprocess.run(['perf','script','-G','-i',dataf,'-F','ip'],capture_output=True,text=True).stdout
for l in out.split():
    c[int(l,16)]+=1
tot=sum(c.values())
asm={}
for line in open(asmf):
    m=re.match(r'\s*([0-9a-f]+):\s+((?:[0-9a-f]{2} )+)\s*(.*)',line)
    if m: asm[int(m.group(1),16)]=m.group(3)
addrs=sorted(asm)
loops=[]
for a in addrs:
    ins=asm[a]
    m=re.match(r'(j\w+)\s+0x([0-9a-f]+)',ins)
    if m:
        t=int(m.group(2),16)
        if t<a and a-t<60000: loops.append((t,a,m.group(1)))
print("total samples",tot)
res=[]
for t,a,j in loops:
    body=[x for x in addrs if t<=x<=a]
    s=sum(c[x] for x in body)
    res.append((s,t,a,j,len(body)))
res.sort(reverse=True)
for s,t,a,j,n in res[:15]:
    body=[asm[x] for x in addrs if t<=x<=a]
    cnt=collections.Counter()
    for i in body:
        op=i.split()[0] if i else ''
        if 'gather' in op: cnt['gather']+=1
        elif 'maskmov' in op: cnt['maskmov']+=1
        elif op.startswith('j'): cnt['branch']+=1
        elif op in ('vptest','vtestps','vmovmskps','vpmovmskb','vmovmskpd'): cnt['masktest']+=1
        elif op.startswith('v') and ('ymm' in i): cnt['ymm_op']+=1
        elif op.startswith('v'): cnt['xmm/scalar_v']+=1
        else: cnt['scalar']+=1
    print(f"loop {hex(t)}-{hex(a)} {j} ninstr={n} samples={s} ({100*s/tot:.1f}%) mix={dict(cnt)}")
