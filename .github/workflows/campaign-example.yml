# Example: a campaign as a matrix of shards, merged and gated in one job.
#
#   build ──▶ shard 1..N (matrix) ──▶ merge: rflysat merge → rflysat report → JUnit, HTML → gate
#
# Copy it into your repository and set CAMPAIGN and SHARDS. A shard job fails only on invalid
# input (2) or an infrastructure error (3); a broken gate (1) is decided once, on the merged
# results, by the merge job, whose exit code is the gate. See docs/scale-out.md.
name: campaign (sharded example)

on:
  workflow_dispatch:
  # schedule:
  #   - cron: "17 2 * * *" # nightly

env:
  CAMPAIGN: campaigns/paper-rt.yaml
  # Number of shards: the matrix below is generated from it, so the two cannot disagree.
  SHARDS: 3

permissions:
  contents: read
  checks: write # the JUnit reporter publishes a check run

jobs:
  build:
    runs-on: ubuntu-latest
    outputs:
      shards: ${{ steps.matrix.outputs.shards }}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/registry
            target
          key: rflysat-build-${{ runner.os }}-${{ hashFiles('Cargo.lock') }}
      # The runner's preinstalled cargo builds it; one build serves every shard and the merge.
      - run: cargo build --release --locked
      - uses: actions/upload-artifact@v4
        with:
          name: rflysat-bin
          path: target/release/rflysat
          if-no-files-found: error
          retention-days: 1
      - id: matrix
        run: echo "shards=$(jq -cn --argjson n "$SHARDS" '[range(1; $n + 1)]')" >> "$GITHUB_OUTPUT"

  shard:
    needs: build
    runs-on: ubuntu-latest
    strategy:
      # Every shard runs to the end: one shard's failure must not cancel the others' evidence.
      fail-fast: false
      matrix:
        shard: ${{ fromJSON(needs.build.outputs.shards) }}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/download-artifact@v4
        with:
          name: rflysat-bin
          path: bin
      - run: chmod +x bin/rflysat && echo "$PWD/bin" >> "$GITHUB_PATH"
      - name: rflysat run (shard ${{ matrix.shard }})
        run: |
          set +e
          rflysat run "$CAMPAIGN" --shard ${{ matrix.shard }}/$SHARDS --out shard-${{ matrix.shard }}
          code=$?
          mkdir -p shard-${{ matrix.shard }}
          echo "$code" > shard-${{ matrix.shard }}/exit-code
          case "$code" in
            0) echo "shard ${{ matrix.shard }}/$SHARDS: every gate held" ;;
            1) echo "::warning title=shard ${{ matrix.shard }}: gate failed (exit 1)::the merge job applies the gate" ;;
            2) echo "::error title=shard ${{ matrix.shard }}: invalid input (exit 2)::see the messages above"; exit 2 ;;
            3) echo "::error title=shard ${{ matrix.shard }}: infrastructure error (exit 3)::not a verdict; re-run this job"; exit 3 ;;
            *) echo "::error title=shard ${{ matrix.shard }}: exit $code::unexpected exit (crash?)"; exit "$code" ;;
          esac
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: shard-${{ matrix.shard }}
          path: shard-${{ matrix.shard }}/
          if-no-files-found: error

  merge:
    needs: [build, shard]
    # Also after failed shards: the merge says which shards are missing and gates.
    if: always() && needs.build.result == 'success'
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/download-artifact@v4
        with:
          name: rflysat-bin
          path: bin
      - run: chmod +x bin/rflysat && echo "$PWD/bin" >> "$GITHUB_PATH"
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
          path: shards # one directory per artifact: shards/shard-1, shards/shard-2, ...
      - name: rflysat merge
        id: merge
        run: |
          set +e
          inputs=()
          worst=0
          for k in $(seq 1 "$SHARDS"); do
            dir=shards/shard-$k
            if [ ! -f "$dir/results.json" ]; then
              echo "::error title=shard $k missing::$dir/results.json was not uploaded (shard exit: $(cat "$dir/exit-code" 2>/dev/null || echo none))"
              code=$(cat "$dir/exit-code" 2>/dev/null || echo 3)
              if [ "$code" = 2 ]; then worst=2; elif [ "$worst" != 2 ]; then worst=3; fi
            fi
            inputs+=("$dir")
          done
          if [ "$worst" != 0 ]; then
            echo "code=$worst" >> "$GITHUB_OUTPUT"
            exit 0
          fi
          rflysat merge "${inputs[@]}" --out merged
          echo "code=$?" >> "$GITHUB_OUTPUT"
      - name: rflysat report
        if: always() && hashFiles('merged/results.json') != ''
        # Exits with the gate (1 = failed) like merge; the Gate step below decides.
        run: rflysat report merged/results.json || [ $? -eq 1 ]
      - name: Publish JUnit
        if: always() && hashFiles('merged/junit.xml') != ''
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: merged/junit.xml
          check_name: rflysat ${{ github.workflow }}
          include_passed: true
          # The gate step below decides; the check run only shows the cases.
          fail_on_failure: false
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: rflysat-report
          path: merged/
          if-no-files-found: warn
      - name: Gate
        if: always()
        env:
          CODE: ${{ steps.merge.outputs.code }}
        run: |
          case "$CODE" in
            0) echo "rflysat gate: every gate held" ;;
            1) echo "::error title=rflysat gate failed (exit 1)::a case broke a gate; see the JUnit check and the rflysat-report artifact" ;;
            2) echo "::error title=rflysat invalid input (exit 2)::the campaign, arguments or a results file are invalid" ;;
            3) echo "::error title=rflysat infrastructure error (exit 3)::shard results missing or rig errors left: not a verdict, re-run the failed jobs" ;;
            "") echo "::error title=rflysat merge did not run::see the merge step"; CODE=3 ;;
            *) echo "::error title=rflysat exit $CODE::unexpected exit (crash?)" ;;
          esac
          exit "$CODE"
