#!/usr/bin/env python3
"""Rules combining the recognitions of several frequency warps, scored on the development set.

  STRATA_VOICE_SECOND_WARP=0 STRATA_VOICE_WARP=W build/bin/voice_choose_thresholds --reuse \
      --dump PREFIX<W>.jsonl          (once per warp W, one front end each)
  tests/voice/combine_warps.py PREFIX 1.00 1.15 1.30 1.45

For each rule (one warp; the sum of the markers' scores over 2-3 warps with the mean or the
greatest gap; the warps agreeing on the best marker under the greatest gap and least margin;
agreeing and summed; the warp whose phone loop scores best) it picks the two thresholds as
tests/voice/thresholds.cc does and prints what they keep, and a leave-one-voice-out check:
the thresholds picked on three voices, scored on the fourth (correct / wrong / others accepted,
summed over the four). bench/results.voice.txt holds a run.
"""
import json, sys, itertools, math
INF=float('inf')
def load(path):
    return [json.loads(l) for l in open(path)]
def choose(items):
    # items: (gap, margin, good)
    gaps=sorted(set(g for g,m,ok in items if ok)); margins=sorted(set([0.0]+[m for g,m,ok in items if ok]),reverse=True)
    best=(-1,0,0)
    for g in gaps:
        for m in margins:
            acc=0;safe=True
            for gg,mm,ok in items:
                if gg<=g and mm>=m:
                    if not ok: safe=False
                    acc+=ok
            if safe and acc>best[0]: best=(acc,g,m)
    if best[0]<=0: return (0,0,0)
    acc,G,M=best
    ng=min([gg for gg,mm,ok in items if not ok and mm>=M and gg>G],default=INF)
    if ng<INF: G=0.5*(G+ng)
    nm=max([mm for gg,mm,ok in items if not ok and gg<=G and mm<M],default=-INF)
    M=0.5*(M+nm) if nm>-INF else 0.5*M
    return G,M
def measures(recs):
    """recs: list over warps of a json record for one utterance -> (best marker, gap, margin)"""
    raise NotImplementedError
def single(r):
    nb=[c for c in r['nbest'] if c['decoded']]
    if not nb: return None,1e9,1e9
    return nb[0]['marker'], r['gap_per_frame'], r['margin_per_frame']
def summed(rs, gapmode='mean'):
    tot={}; frames={}
    for r in rs:
        for c in r['nbest']:
            if not c['decoded']: tot[c['marker']]=-INF; continue
            tot[c['marker']]=tot.get(c['marker'],0)+c['score']
    order=sorted(tot,key=lambda m:-tot[m])
    best=order[0]
    if tot[best]==-INF: return None,1e9,1e9
    gaps=[]; df=0
    for r in rs:
        c=[c for c in r['nbest'] if c['marker']==best][0]
        gaps.append(c['gap_per_frame']); df+=max(1,c['destination_frames'])
    gap=sum(gaps)/len(gaps) if gapmode=='mean' else (max(gaps) if gapmode=='max' else min(gaps))
    margin=(tot[best]-tot[order[1]])/df if len(order)>1 and tot[order[1]]>-INF else 1e9
    return best,gap,margin
def agree(rs):
    ms=[single(r) for r in rs]
    if len(set(m[0] for m in ms))!=1: return ms[0][0],1e9,-1e9
    return ms[0][0], max(m[1] for m in ms), min(m[2] for m in ms)
def mlwarp(rs):
    i=max(range(len(rs)),key=lambda k: rs[k]['garbage_score']/max(1,rs[k]['frames']))
    return single(rs[i])
def evaluate(name, data, fn, verbose=False):
    # data: list of lists of records (per utterance, per warp)
    items=[]; outs=[]
    for rs in data:
        best,g,m=fn(rs)
        said=rs[0]['said']
        ok = bool(said) and best==said
        items.append((g,m,ok)); outs.append((said,best,g,m))
    G,M=choose(items)
    res=score(outs,G,M)
    # leave one voice out
    voices=sorted(set(rs[0]['voice'] for rs in data))
    lo=[0,0,0]
    for v in voices:
        tr=[it for it,rs in zip(items,data) if rs[0]['voice']!=v]
        g2,m2=choose(tr)
        te=[o for o,rs in zip(outs,data) if rs[0]['voice']==v]
        c,w,oa=score(te,g2,m2)
        lo[0]+=c;lo[1]+=w;lo[2]+=oa
    print(f"{name:40s} G {G:7.2f} M {M:6.2f}  correct {res[0]:3d} wrong {res[1]} others-accepted {res[2]}   LOVO {lo[0]}/{lo[1]}/{lo[2]}  top1 {sum(1 for it in items if it[2])}")
    return G,M
def score(outs,G,M):
    c=w=oa=0
    for said,best,g,m in outs:
        acc = best is not None and g<=G and m>=M
        if not acc: continue
        if not said: oa+=1
        elif best==said: c+=1
        else: w+=1
    return c,w,oa
def agreesum(rs):
    ms=[single(r) for r in rs]
    if len(set(m[0] for m in ms))!=1: return ms[0][0],1e9,-1e9
    return summed(rs,'mean')

if __name__=='__main__':
    prefix=sys.argv[1]; warps=sys.argv[2:]
    D={w:load(f"{prefix}{w}.jsonl") for w in warps}
    n=len(D[warps[0]])
    for w in warps: evaluate(f"single {w}", [[D[w][i]] for i in range(n)], lambda rs: single(rs[0]))
    for k in (2,3):
        for combo in itertools.combinations(warps,k):
            data=[[D[w][i] for w in combo] for i in range(n)]
            for gm in ('mean','max'):
                evaluate(f"sum{gm} {'+'.join(combo)}", data, lambda rs,gm=gm: summed(rs,gm))
            evaluate(f"agree {'+'.join(combo)}", data, agree)
            evaluate(f"agreesum {'+'.join(combo)}", data, agreesum)
            evaluate(f"mlwarp {'+'.join(combo)}", data, mlwarp)
