# The battery voltage the bridge read off MiRo-E's sensors/battery, checked (finite, within the
# robot's range) and stamped with the reading's own time, so that the battery learner takes its
# inputs in stamp order and a replay of a bag decides as the live run did.
Header header
float32 voltage        # volts
