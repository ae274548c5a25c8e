# The scores tests/test_regression.py expects of each regression scenario: with the shipped
# robust preset (after) and with the setting that restores the preset before its hardening
# (before: fdd confirm_samples_per_mps 0). Measured by flying them; a change that moves one
# is a change of result, to be explained, not a tolerance to widen.
aileron_float_moderate:
  after:
    status: ok
    false_alarm_count: 0
    faults.0.isolated_as: aileron
    faults.0.delay_s: 1.014939
  before:
    status: ok
    false_alarm_count: 0
    faults.0.isolated_as: aileron
    faults.0.delay_s: 0.574939
aileron_lock_still_air:
  after:
    status: ok
    false_alarm_count: 0
    faults.0.isolated_as: aileron
    faults.0.delay_s: 0.320733
  before:
    status: ok
    false_alarm_count: 0
    faults.0.isolated_as: aileron
    faults.0.delay_s: 0.320733
fault_free_moderate_23mps:
  after:
    status: ok
    false_alarm_count: 0
  before:
    status: ok
    false_alarm_count: 4
fault_free_moderate_gust:
  after:
    status: ok
    false_alarm_count: 0
  before:
    status: ok
    false_alarm_count: 1
fault_free_moderate_turn:
  after:
    status: ok
    false_alarm_count: 0
  before:
    status: ok
    false_alarm_count: 1

