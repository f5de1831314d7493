#!/usr/bin/env python3
"""Where the refusals of a decoded set come from.

  build/bin/voice_choose_thresholds [--test-set] --reuse --dir DIR --dump FILE.jsonl
  tests/voice/refusals.py FILE.jsonl

Reads the dump (one recognition per utterance, judged with the thresholds the run used) and
prints, for the utterances that name a marker and were not routed to it, which check refused
them (the gap, the two front ends hearing different markers, the margin, a look-alike term, no
command recognised) and how they spread over the voices, speeds, noises and recorder rates; then
the utterances naming no marker that were routed.
"""
import collections
import json
import sys


def check(r):
    """The check that refused r (the order of route::Judge), or None when it was accepted."""
    v = r["verdict"]
    if v == "accepted":
        return None
    if v == "ambiguous":
        if not r["warps_agree"]:
            return "front ends disagree"
        if r["nbest"] and "sounds_like" in r["nbest"][0]:
            return "look-alike term"
        return "margin"
    if v == "not on the map":
        return "gap"
    return v


def main(path):
    rows = [json.loads(line) for line in open(path)]
    named = [r for r in rows if r["said"]]
    refused = [r for r in named if check(r) is not None]
    wrong = [r for r in named if check(r) is None and r["nbest"][0]["marker"] != r["said"]]
    print(f"{path}: {len(named)} utterances naming a marker, {len(refused)} refused, "
          f"{len(wrong)} routed to another marker")
    by_check = collections.Counter(check(r) for r in refused)
    print("  refused by the check: " + ", ".join(f"{k} {n}" for k, n in by_check.most_common()))
    for name, key in [("voice", lambda r: r["voice"]),
                      ("speed (wpm)", lambda r: r["speed"]), ("noise", lambda r: r["noise"]),
                      ("recorder rate (Hz)", lambda r: r.get("rate", "?")),
                      ("words", lambda r: "name alone" if len(r["text"].split()) <= 2
                       else "in a command")]:
        total = collections.Counter(key(r) for r in named)
        bad = collections.Counter(key(r) for r in refused)
        cells = ", ".join(f"{k} {bad[k]}/{total[k]}" for k in sorted(total, key=str))
        print(f"  refused / said, by {name}: {cells}")
    for r in refused:
        heard = [w.get("marker", "-") for w in r["other_warps"]]
        print(f"  {r['id']}  {check(r):20s} gap {r['gap_per_frame']:7.2f} margin "
              f"{max(r['margin_per_frame'], -99):7.2f}  {r['said']:10s} heard "
              f"{r['nbest'][0]['marker']} / {', '.join(heard)}  \"{r['text']}\" "
              f"[{r['voice']} {r['speed']} wpm {r.get('rate', '?')} Hz {r['noise']}]")
    others = [r for r in rows if not r["said"]]
    routed = [r for r in others if check(r) is None]
    print(f"utterances naming no marker: {len(others)}, routed {len(routed)}")
    for r in routed:
        print(f"  {r['id']}  routed to {r['nbest'][0]['marker']}: \"{r['text']}\" heard "
              f"\"{r['nbest'][0]['text']}\" [{r['voice']} {r['speed']} wpm {r['noise']}]")


if __name__ == "__main__":
    main(sys.argv[1])
