# Retrograde wave: from segment 10 back to segment 1, otherwise the default PPW.
motility:
  direction: retrograde
