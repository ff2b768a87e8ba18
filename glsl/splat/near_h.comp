// variant-of: near.comp HORIZONTAL
