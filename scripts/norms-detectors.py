#!/usr/bin/env python3
"""Ways of gathering days' evidence of a slowdown, side by side at the same false-change rate.

The "fewer steps" rule of src/history/norms.rs (mean z of the last 3 days, two of them at least
1 out: `current`) against Page's CUSUM (reference k, threshold h), the mean of the last 3 or 4
days standardised for the median's own uncertainty (`std3`, `std4`), a scan over the last 1-5
days (`scan5`) and a test matched to a ramp started within the last 7 days (`ramp7`). The months
are those of src/history/synthetic.rs: 2000 steps a day varying by CV (default a tenth), learnt
over 14 days, a window of 28, the usual range the median and 1.4826 MAD floored at a tenth; the
slowdown to 60 % over a week from day 15. Prints, per detector and threshold, the share of
months whose slowdown is seen within 3 days of its start and the share of ordinary months with
a false change.

    python3 scripts/norms-detectors.py [MONTHS] [CV]

Measured (1000 months, CV 0.1): current 1.0 -> 0.77 within 3 days, 0.243 false a month; 1.25 ->
0.67, 0.118; cusum k 0.75 h 2.0 -> 0.67, 0.127; std3 2.0 -> 0.66, 0.114; scan5 2.6 -> 0.48,
0.073 (current 1.5: 0.49, 0.048); ramp7 2.6 -> 0.45, 0.066. None sees more within 3 days at the
same rate.
"""
import random, math, statistics as st
def med(v):
    return st.median(v)
def usual(vals):
    m=med(vals); mad=med([abs(x-m) for x in vals]); sd=max(1.4826*mad, 0.1*abs(m))
    return m,sd
def month(rng, changed, cv=0.1):
    out=[]
    for d in range(30):
        slow = 1-0.4*min((d-13)/7,1) if changed and d>=14 else 1.0
        out.append(2000*slow*(1+cv*rng.gauss(0,1)))
    return out
LEARN=14; WIN=28
def zs_of(series):
    # causal z for each day from the days before (excluding nothing, detection stops at first flag)
    res=[]
    for i in range(len(series)):
        if i<LEARN: res.append(None); continue
        base=series[max(0,i-WIN):i]
        m,sd=usual(base); n=len(base)
        res.append((-(series[i]-m)/sd, n))
    return res
def det_current(zs, T):
    for i in range(len(zs)):
        if zs[i] is None or i<LEARN+2: continue
        last=[zs[j][0] for j in range(i-2,i+1)]
        if sum(last)/3>=T and sum(1 for z in last if z>=1.0)>=2: return i
    return None
def det_std(zs,T,k=3):
    for i in range(len(zs)):
        if zs[i] is None or i<LEARN+k-1: continue
        n=zs[i][1]
        last=[zs[j][0] for j in range(i-k+1,i+1)]
        s=sum(last)/k/math.sqrt(1/k+math.pi/(2*n))
        if s>=T: return i
    return None
def det_scan(zs,T,K=5):
    for i in range(len(zs)):
        if zs[i] is None: continue
        n=zs[i][1]
        for k in range(1,K+1):
            if i-k+1<LEARN: break
            last=[min(zs[j][0],3.0) for j in range(i-k+1,i+1)]
            s=sum(last)/k/math.sqrt(1/k+math.pi/(2*n))
            if s>=T: return i
    return None
def det_cusum(zs,h,kk=0.5):
    S=0
    for i in range(len(zs)):
        if zs[i] is None: continue
        S=max(0,S+min(zs[i][0],3.0)-kk)
        if S>=h: return i
    return None
def det_ramp(zs,T,L=7):
    for i in range(len(zs)):
        if zs[i] is None: continue
        n=zs[i][1]
        best=-9
        for tau in range(max(LEARN,i-L+1),i+1):
            w=[j-tau+1 for j in range(tau,i+1)]
            num=sum(wj*min(zs[j][0],3.0) for wj,j in zip(w,range(tau,i+1)))
            W=sum(w); W2=sum(x*x for x in w)
            var=W2+ (W*W)*math.pi/(2*n)
            best=max(best,num/math.sqrt(var))
        if best>=T: return i
    return None
import sys
N=int(sys.argv[1]) if len(sys.argv)>1 else 1000
cv=float(sys.argv[2]) if len(sys.argv)>2 else 0.1
rng=random.Random(1)
ch=[zs_of(month(rng,True,cv)) for _ in range(N)]
nu=[zs_of(month(rng,False,cv)) for _ in range(N)]
def evaluate(name,f,params):
    for p in params:
        det=[f(z,p) for z in ch]
        within=sum(1 for d in det if d is not None and 14<=d<=17)/N
        early=sum(1 for d in det if d is not None and d<14)/N
        fa=sum(1 for z in nu if f(z,p) is not None)/N
        print(f"{name} {p:.2f}: within3 {within:.2f} (early {early:.2f}) false-month {fa:.3f}")
evaluate("current",det_current,[1.0,1.25,1.5])
evaluate("std3",lambda z,T:det_std(z,T,3),[2.0,2.3,2.6])
evaluate("std4",lambda z,T:det_std(z,T,4),[2.0,2.3,2.6])
evaluate("scan5",det_scan,[2.3,2.6,2.9])
evaluate("cusum.5",det_cusum,[2.5,3.0,3.5,4.0])
evaluate("cusum.75",lambda z,h:det_cusum(z,h,0.75),[2.0,2.5,3.0])
evaluate("ramp7",det_ramp,[2.3,2.6,2.9])
