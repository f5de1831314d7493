#!/usr/bin/env bash
# speak.sh OUT.wav VOICE SPEED_WPM SOURCE_RATE_HZ NOISE TEXT
# One utterance of the voice test sets: espeak-ng speaks TEXT (22.05 kHz), sox takes it to the
# recorder's rate SOURCE_RATE_HZ (22050, 44100 or 48000), mixes in noise when NOISE is
# pinknoise / whitenoise / brownnoise at 10 dB SNR (RMS of the whole recording against RMS of
# the noise), then resamples to 16 kHz mono 16-bit. sox -R (repeatable random numbers) and -D
# (no dither) make the file the same on every run.
set -euo pipefail
out=$1 voice=$2 speed=$3 rate=$4 noise=$5 text=$6
tmp=$(mktemp -d "${out%.wav}.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
espeak-ng -v "$voice" -s "$speed" -w "$tmp/raw.wav" "$text"
sox -R -D "$tmp/raw.wav" -r "$rate" "$tmp/src.wav"
if [[ $noise != none ]]; then
  rms_db() { sox "$1" -n stats 2>&1 | awk '/^RMS lev dB/ {print $4}'; }
  length=$(sox "$tmp/src.wav" -n stats 2>&1 | awk '/^Length s/ {print $3}')
  sox -R -n -r "$rate" -c 1 -b 16 "$tmp/noise.wav" synth "$length" "$noise"
  speech_db=$(rms_db "$tmp/src.wav")
  noise_db=$(rms_db "$tmp/noise.wav")
  # Both halved (-6 dB) so that their sum does not clip; the noise 10 dB below the speech.
  noise_volume=$(awk -v s="$speech_db" -v n="$noise_db" 'BEGIN {print 0.5 * 10 ^ ((s - 10 - n) / 20)}')
  sox -R -D -m -v 0.5 "$tmp/src.wav" -v "$noise_volume" "$tmp/noise.wav" "$tmp/mixed.wav"
  mv "$tmp/mixed.wav" "$tmp/src.wav"
fi
sox -R -D "$tmp/src.wav" -r 16000 -c 1 -b 16 -e signed "$tmp/out.wav"
mv "$tmp/out.wav" "$out"
